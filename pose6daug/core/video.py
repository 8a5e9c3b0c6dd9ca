"""Preview videos for people (H.264 through PyAV)."""

from __future__ import annotations

import os

import numpy as np

from pose6daug.core.io_utils import atomic


def write_preview(path: str | os.PathLike, views: list[np.ndarray], fps: int) -> None:
    """Write views (each (T, H, W, 3) uint8, the same T and H) side by side as an MP4.  x264's ``ultrafast`` preset:
    a preview for people, about 2.5x cheaper than ``veryfast`` for twice the bytes."""
    import av

    T, H = views[0].shape[:2]
    widths = [v.shape[2] for v in views]
    edges = np.cumsum([0] + widths)
    canvas = np.zeros((H + H % 2, edges[-1] + edges[-1] % 2, 3), np.uint8)  # yuv420p needs even sizes
    with atomic(path) as tmp, av.open(str(tmp), mode="w") as container:
        stream = container.add_stream("libx264", rate=int(fps))
        stream.height, stream.width = canvas.shape[:2]
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "18", "preset": "ultrafast"}
        for t in range(T):
            for v, x0, x1 in zip(views, edges[:-1], edges[1:], strict=False):
                canvas[:H, x0:x1] = v[t]
            for packet in stream.encode(av.VideoFrame.from_ndarray(canvas, format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
