# TartanAir (abandonedfactory) label set: the 30 raw segmentation ids the MTL
# network is trained on (ganlumomo/mtl-segmentation, datasets/tartanair_labels.py),
# mapped in increasing order to the train ids 0..29 (reference-behaviour.md section 5).
# The original reuses Cityscapes names, which mean nothing here, so classes are
# named after their raw id. Note that the mapper treats class 0 (raw id 13) as
# free space, as for every label set.
#
# traversable / untraversable: the abandonedfactory sets of the mapper's coupling
# (reference-behaviour.md section 1.7). Its "unsure" raw ids {152, 160, 163, 226,
# 230, 244, 252} (train ids 6, 8, 9, 22, 24, 25, 29) are in neither set; the
# ground-truth script (scripts/tartanair_traversability_gt.py) counts them as
# traversable. Colours are display colours (RGB) spread around the hue wheel.
name: tartanair

classes:
  - { id: 0,  name: seg_13,    color: [242, 109, 109] }
  - { id: 1,  name: seg_64,    color: [41, 166, 78] }
  - { id: 2,  name: seg_96,    color: [146, 12, 242] }
  - { id: 3,  name: seg_110,   color: [166, 154, 75] }
  - { id: 4,  name: seg_129,   color: [61, 212, 242] }
  - { id: 5,  name: seg_137,   color: [166, 8, 93] }
  - { id: 6,  name: seg_152,   color: [142, 242, 109] }
  - { id: 7,  name: seg_153,   color: [47, 41, 166] }
  - { id: 8,  name: seg_160,   color: [242, 89, 12] }
  - { id: 9,  name: seg_163,   color: [75, 166, 132] }
  - { id: 10, name: seg_164,   color: [227, 61, 242] }
  - { id: 11, name: seg_167,   color: [133, 166, 8] }
  - { id: 12, name: seg_178,   color: [109, 175, 242] }
  - { id: 13, name: seg_184,   color: [166, 41, 67] }
  - { id: 14, name: seg_196,   color: [12, 242, 32] }
  - { id: 15, name: seg_197,   color: [109, 75, 166] }
  - { id: 16, name: seg_199,   color: [242, 182, 61] }
  - { id: 17, name: seg_200,   color: [8, 166, 160] }
  - { id: 18, name: seg_205,   color: [242, 109, 209] }
  - { id: 19, name: seg_207,   color: [98, 166, 41] }
  - { id: 20, name: seg_220,   color: [12, 50, 242] }
  - { id: 21, name: seg_222,   color: [166, 86, 75] }
  - { id: 22, name: seg_226,   color: [61, 242, 137] }
  - { id: 23, name: seg_227,   color: [120, 8, 166] }
  - { id: 24, name: seg_230,   color: [242, 242, 109] }
  - { id: 25, name: seg_244,   color: [41, 129, 166] }
  - { id: 26, name: seg_245,   color: [242, 12, 107] }
  - { id: 27, name: seg_246,   color: [86, 166, 75] }
  - { id: 28, name: seg_250,   color: [92, 61, 242] }
  - { id: 29, name: seg_252,   color: [166, 81, 8] }

# raw segmentation id: train id
learning_map:
  13: 0
  64: 1
  96: 2
  110: 3
  129: 4
  137: 5
  152: 6
  153: 7
  160: 8
  163: 9
  164: 10
  167: 11
  178: 12
  184: 13
  196: 14
  197: 15
  199: 16
  200: 17
  205: 18
  207: 19
  220: 20
  222: 21
  226: 22
  227: 23
  230: 24
  244: 25
  245: 26
  246: 27
  250: 28
  252: 29

traversable: [1, 15, 18, 19, 21]
untraversable: [0, 2, 3, 4, 5, 7, 10, 11, 12, 13, 14, 16, 17, 20, 23, 26, 27, 28]
