"""Hardware in the loop over CAN: rig protocol, emulator, real-time host loop."""
