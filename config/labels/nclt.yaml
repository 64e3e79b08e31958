# NCLT / Cassie label set of MultiLayerMapping: the 14 class ids its semantic
# maps use and the palette all of its semantic markers are drawn with
# (reference-behaviour.md section 3.1; ids not listed there are drawn white).
# Class 0 is free space / unlabelled. traversable / untraversable are the
# Cassie sets that are active at HEAD for every executable (section 1.7).
name: nclt

classes:
  - { id: 0,  name: unlabeled,     color: [255, 255, 255] }
  - { id: 1,  name: water,         color: [30, 144, 250] }
  - { id: 2,  name: road,          color: [250, 250, 250] }
  - { id: 3,  name: sidewalk,      color: [128, 64, 128] }
  - { id: 4,  name: terrain,       color: [128, 128, 0] }
  - { id: 5,  name: building,      color: [250, 128, 0] }
  - { id: 6,  name: vegetation,    color: [107, 142, 35] }
  - { id: 7,  name: car,           color: [0, 0, 142] }
  - { id: 8,  name: person,        color: [220, 20, 60] }
  - { id: 9,  name: bike,          color: [119, 11, 32] }
  - { id: 10, name: pole,          color: [192, 192, 192] }
  - { id: 11, name: stair,         color: [123, 104, 238] }
  - { id: 12, name: traffic-sign,  color: [250, 250, 0] }
  - { id: 13, name: sky,           color: [135, 206, 235] }

traversable: [2, 3, 4, 11]
untraversable: [1, 5, 6, 7, 8, 9, 10, 12, 13]
