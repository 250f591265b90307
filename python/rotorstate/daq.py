"""The laboratory's telemetry (docs/model.md §8), as ``rotorstate daq decode`` and ``rotorstate
daq channels`` read it, into :class:`~rotorstate.Table` objects.

- :func:`decode` — a raw PCM bit stream → frames: ``time_s`` (s), ``frame``, ``ch{i}_v`` (V per
  data word ``i`` from 1, ``b``-bit codes over −5..+5 V), the decoding summary (lost frames
  counted and located) in the metadata (``rotorstate.daq.summary``, ``rotorstate.daq.lost_frames``);
- :func:`channels` — a tagged-word file (the buffer card's) or a PCM stream → the channels of a
  channel map in engineering units, ``azimuth_rad`` from the 1/rev pulse; a scan that lacks a
  word has NaN in that channel (never a shift).

Errors are :class:`~rotorstate.DaqError` (content, formats, maps) or
:class:`~rotorstate.RecordError` (the file), with the command line's messages.
"""

from __future__ import annotations

import os
from typing import Optional, Union

from . import _rotorstate
from ._rotorstate import Table

__all__ = ["decode", "channels"]

_Path = Union[str, "os.PathLike[str]"]


def decode(
    path: _Path,
    format: str = "prdl",
    max_sync_errors: int = 1,
    check: int = 2,
    flywheel: int = 2,
    frame_rate: float = 1000.0,
) -> Table:
    """Decode the raw PCM bit stream ``path`` (most significant bit of each byte first) as
    ``rotorstate daq decode --out`` does: ``format`` ``"prdl"`` (46 words of 10 bits: 2 sync +
    44 data) or a frame-format TOML file; sync words may differ from the pattern by
    ``max_sync_errors`` bits; ``check`` good syncs lock, ``flywheel`` missed syncs are
    tolerated in lock; ``frame_rate`` frames/s gives ``time_s``."""
    return _rotorstate.daq_decode(
        os.fspath(path), format, max_sync_errors, check, flywheel, frame_rate
    )


def channels(
    path: _Path,
    format: str = "tagged",
    map: Optional[_Path] = None,
    rate: float = 1000.0,
    mask: Optional[str] = None,
) -> Table:
    """The channels of the recording ``path`` as ``rotorstate daq channels --out`` extracts
    them: ``format`` ``"tagged"`` (16-bit little-endian words, channel id in the top 6 bits) or
    the frame format of a PCM stream (``"prdl"`` or a TOML file; data word ``i`` is channel
    ``i + 1``); ``map`` ``"prdl"`` (default) or a channel-map or rig TOML file (names, units,
    calibrations, roles: a channel placed on a blade comes out as ``b{k}_acc{i}_mps2`` /
    ``b{k}_pitch_rad``, others as ``{name}_{unit}``); ``rate`` each channel's sample rate, Hz;
    ``mask`` the channels the buffer card passed (``"2,3,7-17"``, tagged files only)."""
    m = None if map is None else os.fspath(map)
    return _rotorstate.daq_channels(os.fspath(path), format, m, rate, mask)
