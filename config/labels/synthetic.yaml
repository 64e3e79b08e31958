# Label set of the built-in synthetic world (datasets/src/synthetic/).
#
# Class ids are the world's class ids; in the mapper class 0 means free space
# (and "no surface" in the world's label images), so it is in neither set.
# `traversable` / `untraversable` are what a semantics-only estimate uses. The
# world's exact traversability ground truth also uses geometry: grass steeper
# than the robot's slope limit, or ground next to a step higher than its step
# limit, is untraversable even though its class is traversable. Mud is
# semantically untraversable (friction 0.2), gravel traversable; curbs are steps.
# Colours are display colours (RGB), SemanticKITTI's where the class exists there.
name: synthetic

classes:
  - { id: 0,  name: unlabeled,  color: [0, 0, 0] }
  - { id: 1,  name: road,       color: [255, 0, 255] }
  - { id: 2,  name: sidewalk,   color: [75, 0, 75] }
  - { id: 3,  name: curb,       color: [255, 150, 255] }
  - { id: 4,  name: terrain,    color: [150, 240, 80] }
  - { id: 5,  name: gravel,     color: [175, 0, 75] }
  - { id: 6,  name: mud,        color: [110, 70, 30] }
  - { id: 7,  name: building,   color: [255, 200, 0] }
  - { id: 8,  name: wall,       color: [255, 120, 50] }
  - { id: 9,  name: car,        color: [100, 150, 245] }
  - { id: 10, name: pole,       color: [255, 240, 150] }
  - { id: 11, name: trunk,      color: [135, 60, 0] }
  - { id: 12, name: vegetation, color: [0, 175, 0] }
  - { id: 13, name: stairs,     color: [255, 90, 180] }

traversable: [1, 2, 4, 5, 13]
untraversable: [3, 6, 7, 8, 9, 10, 11, 12]
