"""Robot plugins: each subpackage ships one robot's MJCF and its :class:`~skillforge.robot.RobotDescription`."""
