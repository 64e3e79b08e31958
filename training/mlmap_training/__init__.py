"""Multitask segmentation network (shared encoder with task-specific attention,
per-task DeepLabv3+-style decoders) used as the reasoning block of mlmap."""

DEFAULT_TASKS = {"semantic": 6, "traversability": 2}
IGNORE_INDEX = 255
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
