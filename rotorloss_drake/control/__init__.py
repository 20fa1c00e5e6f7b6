"""Controllers after rotor loss: reduced-attitude LQR, mixers, position control,
the nominal four-rotor controller, failure detection and the switch."""
