"""Skills: manipulation that uses the environment where closing a hand on an object where
it lies fails (seed 004). Each module is one skill, a state machine over the primitives
that reports an ``Outcome`` with named failures; the behaviours choose when to use one."""
