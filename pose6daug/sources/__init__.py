"""Episodes from elsewhere: robosuite, robomimic and MimicGen HDF5 demonstrations replayed in their own model
(:mod:`pose6daug.sources.hdf5`) and episode folders in the contract (:mod:`pose6daug.sources.folder`)."""
