"""Where episodes come from (:mod:`pose6daug.sources.registry`): the scripted expert recorded in the project's
scene (:mod:`pose6daug.sources.expert`), robosuite, robomimic and MimicGen HDF5 demonstrations replayed in their own
model (:mod:`pose6daug.sources.hdf5`) and episode folders in the contract (:mod:`pose6daug.sources.folder`)."""
