"""Whole burns from the per-frame thrust arcs that were executed (or commanded).

Burns in this emulation are finite and planned frame by frame: a dead-band burn that does
not fit in its frame is clipped at the frame end and its remainder is commanded at the start
of the next frame (gnc_nodes.flight.hover_guidance ``carried_burn_s``), and a translation leg
is one constant-thrust arc per frame. The truth executes each arc with its own errors
(gnc_nodes.truth.thrusters), so one physical burn reaches the ΔV meter as several arcs whose
start and end times meet only to within the timing error. :class:`BurnAssembler` joins arcs
separated by at most ``join_gap_s`` into one burn, across frame boundaries too; a burn that
ends within ``join_gap_s`` of a frame end is held until the next frame shows whether it goes
on. The ΔV of a burn is Σ aᵢ Δtᵢ over its arcs (the open-loop acceleration excluded), its
time τ the mid time of [first on, last off] (Takahashi 2022 §5.1). Units: s, m/s, m/s².
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np

from gnc_nodes.models.thrust import Burn

__all__ = ["AssembledBurn", "BurnAssembler", "assemble_burns"]


@dataclass(frozen=True)
class AssembledBurn:
    """One whole burn: [start_s, end_s] [s], ΔV (3,) [m/s] = Σ acc × duration, arc count."""

    start_s: float
    end_s: float
    delta_v_m_s: np.ndarray
    arcs: int

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def mid_time_s(self) -> float:
        """τ, the burn time [s]: start + duration / 2."""
        return self.start_s + 0.5 * self.duration_s

    def extended(self, arc: Burn) -> "AssembledBurn":
        return AssembledBurn(self.start_s, max(self.end_s, arc.end_s),
                             self.delta_v_m_s + np.asarray(arc.acc, float) * arc.duration_s,
                             self.arcs + 1)

    @classmethod
    def from_arc(cls, arc: Burn) -> "AssembledBurn":
        return cls(float(arc.start_s), float(arc.end_s),
                   np.asarray(arc.acc, float) * float(arc.duration_s), 1)


class BurnAssembler:
    """Joins the thrust arcs of consecutive frames into whole burns (see module docstring).

    join_gap_s [s]: arcs at most this far apart are one burn (default 0.1 s, a hundred times
    the 1 ms execution timing error of the scenarios; the meter cannot separate burns closer
    than this). Overlapping arcs add into one burn.
    """

    def __init__(self, join_gap_s: float = 0.1):
        if not join_gap_s >= 0.0:
            raise ValueError(f"join_gap_s must be >= 0, got {join_gap_s}")
        self.join_gap_s = float(join_gap_s)
        self._open: AssembledBurn | None = None

    @property
    def pending(self) -> AssembledBurn | None:
        """The burn held open at the last frame end (it may continue), if any."""
        return self._open

    def add_frame(self, t_start: float, t_end: float, arcs: Iterable[Burn]) -> list[AssembledBurn]:
        """Feed the arcs of frame (t_start, t_end] [s]; returns the burns known to be complete.

        A burn still on within ``join_gap_s`` of t_end stays pending (returned by a later
        frame, or by :meth:`flush`).
        """
        done: list[AssembledBurn] = []
        for arc in sorted((a for a in arcs if a.duration_s > 0.0), key=lambda a: a.start_s):
            if self._open is not None and arc.start_s - self._open.end_s <= self.join_gap_s:
                self._open = self._open.extended(arc)
            else:
                if self._open is not None:
                    done.append(self._open)
                self._open = AssembledBurn.from_arc(arc)
        if self._open is not None and self._open.end_s < float(t_end) - self.join_gap_s:
            done.append(self._open)
            self._open = None
        return done

    def flush(self) -> list[AssembledBurn]:
        """End of the run: the pending burn, if any, is complete."""
        done, self._open = ([self._open] if self._open is not None else []), None
        return done


def assemble_burns(frames, join_gap_s: float = 0.1) -> list[AssembledBurn]:
    """All burns of a sequence of frames ``(t_start, t_end, arcs)``, the last one flushed."""
    asm = BurnAssembler(join_gap_s)
    out: list[AssembledBurn] = []
    for t_start, t_end, arcs in frames:
        out += asm.add_frame(t_start, t_end, arcs)
    return out + asm.flush()
