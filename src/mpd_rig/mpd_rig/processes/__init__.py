"""Starting the rig's processes: the plan, the Python launcher, the settings across hosts."""
