# Pre-grasp database (seed 001 §3.6): hand poses relative to known object models, each
# with the primitive sequence that executes it. Edit freely or pass your own file to
# `PregraspDB.load`. Per entry:
#   name:      unique within the model
#   hand:      parallel, three_finger or any
#   pos:       tcp position in the object frame [m]            (give pos or pos_rel)
#   pos_rel:   tcp position as fractions of the model's half extents (scales with the object)
#   approach:  the hand's approach direction in the object frame (tcp z)
#   closing:   the direction the fingers close along (tcp y); perpendicular to approach
#   width:     the object's extent across the closing direction [m] (or width_rel: of the
#              full extent along `closing`)
#   sequence:  regular (approach, force grasp, lift) or flat (touch the table, press while closing)
# Object frames are the library's (world/objects.py): hammer and screwdriver lie along x
# with the handle at -x; the mug's handle points along +x; an upright bottle's neck is +z.
hammer:
  - {name: handle, hand: any, pos_rel: [-0.53, 0.0, 0.0], approach: [0, 0, -1], closing: [0, 1, 0], width_rel: 0.29, sequence: flat}
  - {name: handle_by_head, hand: any, pos_rel: [0.45, 0.0, 0.0], approach: [0, 0, -1], closing: [0, 1, 0], width_rel: 0.29, sequence: flat}
screwdriver:
  - {name: handle, hand: any, pos_rel: [-0.55, 0.0, 0.0], approach: [0, 0, -1], closing: [0, 1, 0], width_rel: 1.0, sequence: flat}
mug:
  - {name: body_top, hand: three_finger, pos_rel: [-0.31, 0.0, 0.6], approach: [0, 0, -1], closing: [0, 1, 0], width_rel: 1.0, sequence: regular}
  - {name: body_side, hand: three_finger, pos_rel: [-0.31, 0.0, 0.1], approach: [1, 0, 0], closing: [0, 1, 0], width_rel: 1.0, sequence: regular}
bottle:
  - {name: neck_top, hand: any, pos_rel: [0.0, 0.0, 0.72], approach: [0, 0, -1], closing: [1, 0, 0], width_rel: 0.4, sequence: regular}
  - {name: body_side, hand: any, pos_rel: [0.0, 0.0, -0.28], approach: [1, 0, 0], closing: [0, 1, 0], width_rel: 1.0, sequence: regular}
