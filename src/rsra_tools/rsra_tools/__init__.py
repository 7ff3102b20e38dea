"""rsra_tools package of rsra-hil."""
