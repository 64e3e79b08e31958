# Cityscapes label set as the mapper uses it: class id = Cityscapes trainId + 1
# (trainIds 0..18, reference-behaviour.md section 5), class 0 = free space /
# unlabelled, as in MultiLayerMapping's KITTI/Cityscapes palette (section 3.1).
# Inputs must already carry these ids (network trainId + 1), so there is no
# learning_map. Colours are the Cityscapes benchmark's (RGB).
# traversable: road, sidewalk, terrain (scripts/demo_nvidia_segmentation.py).
name: cityscapes

classes:
  - { id: 0,  name: unlabeled,     color: [0, 0, 0] }
  - { id: 1,  name: road,          color: [128, 64, 128] }
  - { id: 2,  name: sidewalk,      color: [244, 35, 232] }
  - { id: 3,  name: building,      color: [70, 70, 70] }
  - { id: 4,  name: wall,          color: [102, 102, 156] }
  - { id: 5,  name: fence,         color: [190, 153, 153] }
  - { id: 6,  name: pole,          color: [153, 153, 153] }
  - { id: 7,  name: traffic-light, color: [250, 170, 30] }
  - { id: 8,  name: traffic-sign,  color: [220, 220, 0] }
  - { id: 9,  name: vegetation,    color: [107, 142, 35] }
  - { id: 10, name: terrain,       color: [152, 251, 152] }
  - { id: 11, name: sky,           color: [70, 130, 180] }
  - { id: 12, name: person,        color: [220, 20, 60] }
  - { id: 13, name: rider,         color: [255, 0, 0] }
  - { id: 14, name: car,           color: [0, 0, 142] }
  - { id: 15, name: truck,         color: [0, 0, 70] }
  - { id: 16, name: bus,           color: [0, 60, 100] }
  - { id: 17, name: train,         color: [0, 80, 100] }
  - { id: 18, name: motorcycle,    color: [0, 0, 230] }
  - { id: 19, name: bicycle,       color: [119, 11, 32] }

traversable: [1, 2, 10]
untraversable: [3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14, 15, 16, 17, 18, 19]
