"""The offline run: the rig's cores stepped in one process, as the nodes step them."""
