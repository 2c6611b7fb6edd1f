"""Demonstration videos: what a demonstrator other than the robot does on camera, and the dataset that holds them.

``recording`` is one demonstration in memory (images per view, ground truth); ``dataset`` the format on disk
(versioned, readable with numpy, OpenCV and json alone, every file checked on open); ``generate`` fills a
dataset from a task that can be demonstrated (``skillforge.capabilities.Demonstrates``) in worker processes,
the command ``skillforge demos``.
"""
