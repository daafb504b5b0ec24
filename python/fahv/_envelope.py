"""Min/max (envelope) decimation of long traces to the pixel grid, done when a line is drawn.

A 300-s trace recorded every 10 ms has 30,001 samples; an axes of a saved figure is about
500 pixels wide. What a pixel column of a line shows is the vertical span from its
smallest to its largest sample, so `EnvelopeLine` and `EnvelopeCollection` keep, at draw
time and in display coordinates, each pixel column's first minimum and first maximum
(plus the trace's first and last samples): a chattering signal still draws as a solid
band, isolated spikes survive, and every column's extremes are drawn exactly
(`envelope_indices`). The data stay whole (`get_xydata`): zooming in on a figure redraws
from them. The path matplotlib's layout sees (`EnvelopeLine.get_path`: legend placement,
data limits) is the envelope too, which has the same bounding box as the data.
"""

from __future__ import annotations

import copy

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D
from matplotlib.path import Path

#: A trace with at most this many samples per pixel column of its axes is drawn as given.
SAMPLES_PER_COLUMN = 2


def envelope_mask(columns: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Which samples keep every column's smallest and largest value: a boolean array
    shaped as `values`, (n,) or (lines, n), all lines sharing `columns`.

    `columns` is the pixel column of every sample (integers, non-decreasing); NaN values
    are ignored. Each column keeps the first index of its minimum and of its maximum; a
    column whose values are all NaN keeps its first sample, so that a gap in the trace
    stays a gap. The first and last samples are always kept (the line starts and ends
    where the trace does).
    """
    columns, values = np.asarray(columns), np.asarray(values, dtype=float)
    one = values.ndim == 1
    values = np.atleast_2d(values)
    lines, n = values.shape
    keep = np.zeros((lines, n + 1), dtype=bool)  # the extra column absorbs "no such sample"
    if n:
        new = np.empty(n, dtype=bool)
        new[0], new[1:] = True, columns[1:] != columns[:-1]
        starts = np.flatnonzero(new)
        column_of = np.cumsum(new) - 1  # which column each sample is in (0, 1, ...)
        with np.errstate(invalid="ignore"):  # all-NaN columns give NaN: handled below
            lo, hi = np.fmin.reduceat(values, starts, axis=1), np.fmax.reduceat(values, starts, axis=1)
        index = np.arange(n)
        row = np.arange(lines)[:, None]
        for extreme in (lo, hi):  # the first sample equal to its column's extreme, n if none
            keep[row, np.minimum.reduceat(np.where(values == extreme[:, column_of], index, n), starts, axis=1)] = True
        keep[:, starts] |= np.isnan(lo)
        keep[:, [0, n - 1]] = True
    keep = keep[:, :n]
    return keep[0] if one else keep


def envelope_indices(columns: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The indices `envelope_mask` keeps of one trace, in order."""
    return np.flatnonzero(envelope_mask(columns, values))


def _pixel_columns(x_data: np.ndarray, x_display: np.ndarray, width_px: float):
    """Pixel column of every sample, or None when the trace is to be drawn as given: short
    enough for its axes, or not monotonic in x (then columns mean nothing)."""
    n = x_display.shape[-1]
    if n <= SAMPLES_PER_COLUMN * max(width_px, 1.0):
        return None
    ok = np.isfinite(x_display)
    if not ok.all():
        # A NaN y makes the transformed x NaN as well (0 * NaN in the affine part): such a
        # sample's column follows from its x, the display x being monotonic in it.
        if not ok.any() or not np.all(np.isfinite(x_data)) or np.any(np.diff(x_data) < 0):
            return None
        x_display = np.interp(x_data, x_data[ok], x_display[ok])
    if np.any(np.diff(x_display) < 0):
        return None
    return np.floor(x_display).astype(np.int64)


def _axes_width(artist) -> float:
    """Width in pixels of the axes (or figure) the artist is drawn in, at the drawing dpi."""
    holder = artist.axes if artist.axes is not None else artist.get_figure()
    return float(holder.bbox.width) if holder is not None else 0.0


class EnvelopeLine(Line2D):
    """A `Line2D` drawn as its pixel-column envelope (see the module). A line with markers
    or a step drawstyle draws every sample."""

    def draw(self, renderer):
        keep = self._envelope()
        if keep is None:
            return super().draw(renderer)
        xy = self.get_xydata()
        shown = copy.copy(self)  # a throwaway twin: this line's data stay whole
        shown.stale_callback = None
        shown.set_data(xy[keep, 0], xy[keep, 1])
        return Line2D.draw(shown, renderer)

    def get_path(self):
        """The path as drawn: the envelope at the current pixel grid (same bounding box as
        the data, which `get_xydata` returns whole)."""
        path = super().get_path()
        keep = self._envelope()
        return path if keep is None else Path(path.vertices[keep])

    def _envelope(self):
        """Indices of the samples drawn, or None for all of them."""
        marker = self.get_marker()
        if self.get_drawstyle() != "default" or marker not in (None, "", " ", "None", "none"):
            return None
        xy = self.get_xydata()
        if len(xy) <= SAMPLES_PER_COLUMN * max(_axes_width(self), 1.0):
            return None
        shown = self.get_transform().transform(xy)
        columns = _pixel_columns(xy[:, 0], shown[:, 0], _axes_width(self))
        return None if columns is None else envelope_indices(columns, shown[:, 1])


class EnvelopeCollection(LineCollection):
    """A `LineCollection` (e.g. the runs of a Monte-Carlo) whose every line is drawn as its
    pixel-column envelope; one artist for many lines."""

    def draw(self, renderer):
        segments = self._envelope_segments()
        if segments is None:
            return super().draw(renderer)
        shown = copy.copy(self)
        shown.stale_callback = None
        shown.set_segments(segments)
        return LineCollection.draw(shown, renderer)

    def _envelope_segments(self):
        """The decimated segments, or None when no line is decimated."""
        vertices = [p.vertices for p in self.get_paths()]
        if not vertices:
            return None
        transform, width = self.get_transform(), _axes_width(self)
        same_x = all(v.shape == vertices[0].shape and np.array_equal(v[:, 0], vertices[0][:, 0]) for v in vertices)
        if same_x:  # one grid (a campaign's runs): all lines in one vectorized pass
            shown = transform.transform(np.concatenate(vertices)).reshape(len(vertices), -1, 2)
            columns = _pixel_columns(vertices[0][:, 0], shown[0, :, 0], width)
            if columns is None:
                return None
            keep = envelope_mask(columns, shown[:, :, 1])
            return [v[k] for v, k in zip(vertices, keep)]
        out, changed = [], False
        for v in vertices:
            shown = transform.transform(v)
            columns = _pixel_columns(v[:, 0], shown[:, 0], width)
            changed |= columns is not None
            out.append(v if columns is None else v[envelope_indices(columns, shown[:, 1])])
        return out if changed else None
