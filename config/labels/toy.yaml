# The toy example's label set (sim_unstructured_annotated, num_class 4) with
# the palette of the original toy markers (reference-behaviour.md section 3.1).
# The scene's three classes have no names in the data; these say which is which
# by colour only. The class sets are the original's toy experiment's
# (reference-behaviour.md section 1.7): class 1 traversable, 2 and 3 not.
name: toy

classes:
  - { id: 0, name: free,    color: [255, 255, 255] }
  - { id: 1, name: class-1, color: [255, 0, 0] }
  - { id: 2, name: class-2, color: [70, 130, 180] }
  - { id: 3, name: class-3, color: [218, 112, 214] }

traversable: [1]
untraversable: [2, 3]
