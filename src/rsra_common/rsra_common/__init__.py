"""rsra_common package of rsra-hil."""
