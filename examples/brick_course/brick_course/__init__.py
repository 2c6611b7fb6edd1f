"""Example task plugin: pick a brick off a pallet and lay it at the end of a course."""
