"""gr00t_flow: a small GR00T-style flow-matching policy, trainable on CPU (see :mod:`.modeling_gr00t_flow`)."""
