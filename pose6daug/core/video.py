"""Preview videos for people (H.264 through PyAV)."""

from __future__ import annotations

import os

import numpy as np


def write_preview(path: str | os.PathLike, views: list[np.ndarray], fps: int) -> None:
    """Write views (each (T, H, W, 3) uint8) side by side as an MP4."""
    import av

    frames = np.concatenate(views, axis=2)
    T, H, W, _ = frames.shape
    pad_h, pad_w = H % 2, W % 2  # yuv420p needs even sizes
    with av.open(str(path), mode="w") as container:
        stream = container.add_stream("libx264", rate=int(fps))
        stream.width, stream.height = W + pad_w, H + pad_h
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "18", "preset": "veryfast"}
        for f in frames:
            if pad_h or pad_w:
                f = np.pad(f, ((0, pad_h), (0, pad_w), (0, 0)))
            for packet in stream.encode(av.VideoFrame.from_ndarray(np.ascontiguousarray(f), format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
