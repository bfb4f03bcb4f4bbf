"""Video files: H.264 MP4 written through ``mediapy.VideoWriter``, and read back.

Frames go to :class:`mediapy.VideoWriter` (libx264, yuv420p, CRF 20), pointed at the
ffmpeg on the PATH or, without one, at the binary ``imageio-ffmpeg`` ships
(:func:`ensure_ffmpeg`). Two things mediapy leaves to its caller are done here:

- **A clean interrupt.** A Ctrl-C in a terminal reaches ffmpeg too (it is in the same
  process group), so when Python's ``KeyboardInterrupt`` unwinds, closing the writer
  would fail a second time on the dead pipe and hide the interrupt. On any exception the
  writer is closed quietly, ffmpeg is stopped if it still runs, and the first exception
  propagates: the caller's :func:`adcs_mj.simulation.results.atomic_write` then removes
  the partial file.
- **One line on failure.** mediapy raises ffmpeg's whole stderr; the error here keeps its
  last line: ``ffmpeg could not write PATH: WHY``.

Videos are written to a temporary name (``atomic_write``), so the container is named
explicitly (``-f mp4``) rather than guessed from the file's extension.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adcs_mj.progress import Progress
from adcs_mj.simulation.results import atomic_write

__all__ = ["VideoEncoder", "encode_frames", "ensure_ffmpeg", "read_video",
           "default_permissions"]


def default_permissions(path) -> None:
    """Give ``path`` the permissions of a new file (the temporary file of
    ``atomic_write`` is private, 0600; a video is for sharing)."""
    import os

    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def ensure_ffmpeg() -> str:
    """The ffmpeg videos are encoded with: ``ffmpeg`` on the PATH, else imageio-ffmpeg's.

    mediapy is pointed at the same binary, so it encodes the videos and
    ``mediapy.read_video`` reads them in this process without an ``ffmpeg`` on the PATH.

    Returns
    -------
    str
        The path of the ffmpeg executable.
    """
    import shutil

    import mediapy

    exe = shutil.which("ffmpeg")
    if exe is None:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()
        mediapy.set_ffmpeg(exe)
    return exe


def _last_line(text: str, fallback: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1] if lines else fallback


class VideoEncoder:
    """RGB frames to an H.264 MP4 through :class:`mediapy.VideoWriter`.

    Parameters
    ----------
    path : str or Path
        The file to write (any name: the container is always MP4).
    width, height : int
        Frame size, pixels (even, for yuv420p).
    fps : float
        Frames per second.

    Used as a context: ``with VideoEncoder(path, 320, 240, 30.0) as enc: enc.add(frame)``
    for each ``(240, 320, 3)`` uint8 frame; leaving the context closes the file.
    """

    def __init__(self, path, width: int, height: int, fps: float):
        self.path = str(path)
        self._shape = (height, width, 3)
        self._fps = float(fps)
        self._writer = None

    def __enter__(self) -> VideoEncoder:
        import mediapy

        ensure_ffmpeg()
        writer = mediapy.VideoWriter(self.path, self._shape[:2], codec="libx264",
                                     encoded_format="yuv420p", crf=20, fps=self._fps,
                                     ffmpeg_args=["-f", "mp4"])
        try:
            writer.__enter__()
        except RuntimeError as exc:
            raise RuntimeError(f"ffmpeg could not write {self.path}: "
                               f"{_last_line(str(exc), 'it did not start')}") from None
        self._writer = writer
        return self

    def add(self, frame: np.ndarray) -> None:
        """Append one frame, shape (height, width, 3), uint8."""
        if frame.shape != self._shape or frame.dtype != np.uint8:
            raise ValueError(f"a frame must be {self._shape} uint8, got {frame.shape} "
                             f"{frame.dtype}")
        try:
            self._writer.add_image(frame)
        except (RuntimeError, BrokenPipeError) as exc:
            raise RuntimeError(f"ffmpeg could not write {self.path}: "
                               f"{_last_line(str(exc), 'it stopped')}") from None

    def __exit__(self, exc_type, exc, tb) -> None:
        writer, self._writer = self._writer, None
        if writer is None:
            return
        if exc_type is None:
            try:
                writer.close()
            except (RuntimeError, BrokenPipeError) as err:
                raise RuntimeError(f"ffmpeg could not write {self.path}: "
                                   f"{_last_line(str(err), 'it failed')}") from None
            return
        # interrupted or failed: the first exception is the one to report
        try:
            writer.close()
        except Exception:  # noqa: BLE001 - ffmpeg already stopped by the same Ctrl-C
            pass
        proc = getattr(writer, "_proc", None)  # mediapy keeps the process only here
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()


def encode_frames(out_path: Path, frame, t_frames, width: int, height: int, fps: float,
                  factors: str, quiet: bool) -> Path:
    """Encode ``frame(t)`` for every ``t`` in ``t_frames`` (s) to ``out_path`` (H.264 MP4,
    written atomically), with progress on stderr unless ``quiet``.

    Parameters
    ----------
    out_path : Path
    frame : callable
        ``frame(t_s) -> (height, width, 3) uint8`` image.
    t_frames : array_like
        Simulated time of each frame, s.
    width, height : int
        Pixels.
    fps : float
        Frames per second of the video.
    factors : str
        The motion magnifications, for the progress line.
    quiet : bool

    Returns
    -------
    Path
        ``out_path``.
    """
    progress = Progress("render", total=len(t_frames), quiet=quiet, min_interval_s=3.0)
    progress.log(f"{len(t_frames)} frames of {width}x{height} at {fps:g} fps ({factors}) "
                 f"-> {out_path}")

    def write(tmp):
        with VideoEncoder(tmp, width, height, fps) as encoder:
            for t in t_frames:
                encoder.add(frame(float(t)))
                progress.advance()
        default_permissions(tmp)

    atomic_write(out_path, write)
    progress.finish()
    return out_path


def read_video(path) -> tuple[np.ndarray, float]:
    """Decode a video into RGB frames (n, height, width, 3), uint8, and its frame rate.

    Uses imageio-ffmpeg's reader, which works with any ffmpeg. ``mediapy.read_video``
    reads the videos too (it passes ``-vsync``, which the ffmpeg 9 of imageio-ffmpeg 0.8
    rejects, hence the bound ``imageio-ffmpeg<0.8``).
    """
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path), pix_fmt="rgb24")
    meta = next(gen)
    w, h = meta["size"]
    frames = [np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in gen]
    return np.stack(frames) if frames else np.empty((0, h, w, 3), np.uint8), float(meta["fps"])
