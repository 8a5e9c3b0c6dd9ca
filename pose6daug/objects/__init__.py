"""The object library: robosuite's graspable assets and procedural instances, in the canonical frame."""

from pose6daug.objects.library import ObjectInfo, build_object, library_specs, load_object

__all__ = ["ObjectInfo", "build_object", "library_specs", "load_object"]
