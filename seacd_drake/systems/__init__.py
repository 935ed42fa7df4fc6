"""The physical systems: plant, damper laws, motion, gearmotor, free play, contact,
encoders, servo, faults, and the recorder and crossing detector the diagrams wire in."""
