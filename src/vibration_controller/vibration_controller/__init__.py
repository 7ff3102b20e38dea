"""vibration_controller package of rsra-hil."""
