"""Design procedures: functions from a plant (or its matrices) and weights to frozen results."""
