# The clearing bench with the learned skill selector (perception.skill_net) instead of the rules.
selector: learned
