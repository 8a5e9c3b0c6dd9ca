"""The policy types (:mod:`pose6daug.learn.policies.registry`), each in lerobot's layout: ``<name>/configuration_<name>.py``
and ``<name>/modeling_<name>.py``."""
