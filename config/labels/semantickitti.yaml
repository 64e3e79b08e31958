# SemanticKITTI label set as used by the mapper.
#
# Raw ids are the low 16 bits of each uint32 in a `.label` file (the high 16
# bits are the instance id). `learning_map` sends them to the 20 train ids of
# the SemanticKITTI benchmark; every raw id not listed maps to 0. Moving
# classes (252..259) map to their static class. Colours are the benchmark's
# usual ones, given here as RGB. In the mapper class 0 means free space.
name: semantickitti

classes:
  - { id: 0,  name: unlabeled,     color: [0, 0, 0] }
  - { id: 1,  name: car,           color: [100, 150, 245] }
  - { id: 2,  name: bicycle,       color: [100, 230, 245] }
  - { id: 3,  name: motorcycle,    color: [30, 60, 150] }
  - { id: 4,  name: truck,         color: [80, 30, 180] }
  - { id: 5,  name: other-vehicle, color: [0, 0, 255] }
  - { id: 6,  name: person,        color: [255, 30, 30] }
  - { id: 7,  name: bicyclist,     color: [255, 40, 200] }
  - { id: 8,  name: motorcyclist,  color: [150, 30, 90] }
  - { id: 9,  name: road,          color: [255, 0, 255] }
  - { id: 10, name: parking,       color: [255, 150, 255] }
  - { id: 11, name: sidewalk,      color: [75, 0, 75] }
  - { id: 12, name: other-ground,  color: [175, 0, 75] }
  - { id: 13, name: building,      color: [255, 200, 0] }
  - { id: 14, name: fence,         color: [255, 120, 50] }
  - { id: 15, name: vegetation,    color: [0, 175, 0] }
  - { id: 16, name: trunk,         color: [135, 60, 0] }
  - { id: 17, name: terrain,       color: [150, 240, 80] }
  - { id: 18, name: pole,          color: [255, 240, 150] }
  - { id: 19, name: traffic-sign,  color: [255, 0, 0] }

# raw id: train id
learning_map:
  0: 0      # unlabeled
  1: 0      # outlier
  10: 1     # car
  11: 2     # bicycle
  13: 5     # bus
  15: 3     # motorcycle
  16: 5     # on-rails
  18: 4     # truck
  20: 5     # other-vehicle
  30: 6     # person
  31: 7     # bicyclist
  32: 8     # motorcyclist
  40: 9     # road
  44: 10    # parking
  48: 11    # sidewalk
  49: 12    # other-ground
  50: 13    # building
  51: 14    # fence
  52: 0     # other-structure
  60: 9     # lane-marking
  70: 15    # vegetation
  71: 16    # trunk
  72: 17    # terrain
  80: 18    # pole
  81: 19    # traffic-sign
  99: 0     # other-object
  252: 1    # moving-car
  253: 7    # moving-bicyclist
  254: 6    # moving-person
  255: 8    # moving-motorcyclist
  256: 5    # moving-on-rails
  257: 5    # moving-bus
  258: 4    # moving-truck
  259: 5    # moving-other-vehicle

# Other readings of the ground truth for evaluation (`mlmap eval points
# --label-set NAME`; `default` is learning_map): raw ids whose class differs.
evaluation_maps:
  original: {60: 0}   # the original evaluation's reading: lane-marking is unlabelled

# Train ids a ground robot can drive on (road, parking, sidewalk, other-ground, terrain).
traversable: [9, 10, 11, 12, 17]
untraversable: [1, 2, 3, 4, 5, 6, 7, 8, 13, 14, 15, 16, 18, 19]
