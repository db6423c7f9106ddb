"""The immutable model of a robot: limbs, joints, links, platform (robot), the serial chain and damping (serial_chain), a solved pose (pose), materials and mass properties."""
