"""rsra_sim package of rsra-hil."""
