"""A small plotting canvas on Pillow: axes, lines, bands, markers, text, legends, PNG out.

`analyze` draws two figures per run and is meant to be faster than parsing the log with
pymavlink, start-up included. Importing matplotlib's figure machinery alone costs about
0.5 s of CPU a run, as much as pymavlink's whole run on a small log; Pillow (which matplotlib
itself uses to write PNGs) imports in about 25 ms. What the figures need is drawn here: data
is mapped to pixels, decimated to what a pixel column can show, drawn at twice the size and
reduced for smooth lines, with matplotlib's own DejaVu Sans font when it is installed.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

SCALE = 2
"""Drawn at this many pixels per output pixel, then reduced: smooth lines and text."""
PNG_COMPRESSION = 1
"""zlib level: the default 6 takes several times as long; figures of flat colours pack well
at 1 too."""
Colour = str | tuple[int, int, int]


def _font_path(bold: bool = False) -> str | None:
    spec = importlib.util.find_spec("matplotlib")  # found, not imported
    if spec is None or not spec.submodule_search_locations:
        return None
    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    path = Path(next(iter(spec.submodule_search_locations))) / "mpl-data" / "fonts" / "ttf" / name
    return str(path) if path.exists() else None


_FONTS: dict[tuple[int, bool], ImageFont.FreeTypeFont | ImageFont.ImageFont] = {}


def font(size_pt: float, bold: bool = False) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    px = round(size_pt * SCALE * 1.35)
    key = (px, bold)
    if key not in _FONTS:
        path = _font_path(bold)
        _FONTS[key] = (ImageFont.truetype(path, px) if path
                       else ImageFont.load_default(size=px))
    return _FONTS[key]


def rgba(colour: Colour, alpha: float = 1.0) -> tuple[int, int, int, int]:
    if isinstance(colour, str):
        c = colour.lstrip("#")
        r, g, b = int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)
    else:
        r, g, b = colour
    return (r, g, b, round(255 * alpha))


def nice_ticks(lo: float, hi: float, target: int = 6) -> np.ndarray:
    """Round tick values (1, 2, 2.5 or 5 times a power of ten apart) covering [lo, hi]."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return np.array([lo])
    raw = (hi - lo) / max(target - 1, 1)
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * mag >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    return np.arange(first, hi + step * 1e-6, step)


def tick_label(v: float, step: float) -> str:
    digits = max(0, -math.floor(math.log10(step) + 1e-9)) if step > 0 else 0
    return f"{v:.{digits}f}" if digits else f"{v:.0f}"


@dataclass
class LegendEntry:
    label: str
    colour: Colour
    kind: str = "line"
    """"line", "dash", "thick", "patch" or a marker ("o", "O" a ring, "s", ">")."""
    alpha: float = 1.0


class Canvas:
    """A white figure of width x height output pixels."""

    def __init__(self, width_px: int, height_px: int) -> None:
        self.size = (width_px, height_px)
        self.image = Image.new("RGB", (width_px * SCALE, height_px * SCALE), "white")
        self.draw = ImageDraw.Draw(self.image, "RGBA")  # RGBA colours blend into the RGB image
        self.areas: list[tuple[float, float, float, float]] = []

    def clip(self) -> None:
        """White over everything outside the axes: data drawn past their edges is cut off.

        Axes are stacked one above the other; drawing straight onto one RGB image and
        blanking the margins with a few rectangles is several times cheaper than a
        transparent layer per axes, or a mask, laid on afterwards."""
        width, height = self.image.size
        white = (255, 255, 255)
        y = 0.0
        for left, top, right, bottom in sorted(self.areas, key=lambda r: r[1]):
            if top * SCALE > y:
                self.draw.rectangle((0, y, width, top * SCALE - 1), fill=white)
            self.draw.rectangle((0, top * SCALE, left * SCALE - 1, bottom * SCALE), fill=white)
            self.draw.rectangle((right * SCALE + 1, top * SCALE, width, bottom * SCALE),
                                fill=white)
            y = bottom * SCALE + 1
        if y < height:
            self.draw.rectangle((0, y, width, height), fill=white)

    def text(self, x_px: float, y_px: float, text: str, size_pt: float = 8,
             colour: Colour = "#222222", anchor: str = "la", bold: bool = False) -> None:
        self.draw.text((x_px * SCALE, y_px * SCALE), text, fill=rgba(colour), anchor=anchor,
                       font=font(size_pt, bold))

    def vertical_text(self, x_px: float, y_px: float, text: str, size_pt: float = 8) -> None:
        """Text turned 90 degrees anticlockwise, centred on (x, y)."""
        f = font(size_pt)
        box = f.getbbox(text)
        w, h = box[2] - box[0] + 4, box[3] - box[1] + 8
        tile = Image.new("RGBA", (w, h), (255, 255, 255, 0))
        ImageDraw.Draw(tile).text((2 - box[0], 4 - box[1]), text, fill=rgba("#222222"), font=f)
        tile = tile.rotate(90, expand=True)
        self.image.paste(tile, (round(x_px * SCALE - tile.width / 2),
                                round(y_px * SCALE - tile.height / 2)), tile)

    def legend(self, x_px: float, y_px: float, entries: Sequence[LegendEntry],
               size_pt: float = 7) -> None:
        """Entries one per line from (x, y) down, each with its symbol."""
        row = size_pt * 1.9
        for k, e in enumerate(entries):
            y = y_px + k * row + row / 2
            x0, x1 = x_px * SCALE, (x_px + 18) * SCALE
            ys = y * SCALE
            c = rgba(e.colour, e.alpha)
            if e.kind == "patch":
                self.draw.rectangle((x0, ys - 4 * SCALE, x1, ys + 4 * SCALE), fill=c)
            elif e.kind in ("line", "thick"):
                self.draw.line((x0, ys, x1, ys), fill=c, width=(3 if e.kind == "thick" else 2)
                               * SCALE)
            elif e.kind == "dash":
                for a in range(3):
                    self.draw.line((x0 + a * 7 * SCALE, ys, x0 + (a * 7 + 4) * SCALE, ys),
                                   fill=c, width=SCALE)
            else:
                marker(self.draw, (x0 + x1) / 2, ys, e.kind, 4 * SCALE, c)
            self.text(x_px + 23, y, e.label, size_pt, anchor="lm")

    def save(self, path: str | Path) -> None:
        out = self.image.reduce(SCALE) if SCALE > 1 else self.image
        out.save(path, format="PNG", compress_level=PNG_COMPRESSION)


def marker(draw: ImageDraw.ImageDraw, x: float, y: float, kind: str, r: float,
           fill: tuple[int, int, int, int], angle_rad: float = 0.0,
           outline: tuple[int, int, int, int] | None = None) -> None:
    """A marker centred on (x, y) in drawing pixels; ">" points along angle_rad (screen)."""
    if kind == "o":
        draw.ellipse((x - r, y - r, x + r, y + r), fill=fill, outline=outline, width=SCALE)
    elif kind == "O":  # a ring: what lies under it stays visible
        draw.ellipse((x - r, y - r, x + r, y + r), outline=fill, width=2 * SCALE)
    elif kind == "s":
        draw.rectangle((x - r, y - r, x + r, y + r), fill=fill, outline=outline, width=SCALE)
    else:
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        pts = [(x + 1.4 * r * c, y + 1.4 * r * s),
               (x - r * c - 0.9 * r * s, y - r * s + 0.9 * r * c),
               (x - r * c + 0.9 * r * s, y - r * s - 0.9 * r * c)]
        draw.polygon(pts, fill=fill, outline=outline)


def _runs(x: np.ndarray, y: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of each run of finite points."""
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return []
    edges = np.flatnonzero(np.diff(np.r_[False, ok, False].astype(np.int8)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def decimate(xp: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points of a line in pixels, reduced to at most four per pixel column (first, lowest,
    highest, last), in order: the drawn line is the same, the points are far fewer."""
    n = xp.size
    if n < 8:
        return xp, yp
    col = np.floor(xp).astype(np.int64)
    starts = np.r_[0, np.flatnonzero(np.diff(col)) + 1]
    if starts.size * 4 >= n:
        return xp, yp
    ends = np.r_[starts[1:], n] - 1
    lo = np.minimum.reduceat(yp, starts)
    hi = np.maximum.reduceat(yp, starts)
    # Per column: first, min, max, last (min and max in x order are not kept; a column is
    # narrower than the line, so their order does not show).
    xs = np.column_stack((xp[starts], xp[starts], xp[ends], xp[ends])).ravel()
    ys = np.column_stack((yp[starts], lo, hi, yp[ends])).ravel()
    return xs, ys


class Axes:
    """A plot area at (left, top, right, bottom) output pixels with data limits.

    Draw the background (bands, grid) first, then the data; `Canvas.clip` then cuts off what
    went past the edges, and `finish` draws the frame.
    """

    def __init__(self, canvas: Canvas, rect_px: tuple[float, float, float, float],
                 xlim: tuple[float, float], ylim: tuple[float, float]) -> None:
        self.canvas = canvas
        self.rect = rect_px
        self.xlim, self.ylim = xlim, ylim
        left, top, right, bottom = rect_px
        self.x0, self.y0 = left * SCALE, top * SCALE
        self.w, self.h = (right - left) * SCALE, (bottom - top) * SCALE
        self.draw = canvas.draw
        self.back_draw = canvas.draw
        canvas.areas.append(rect_px)

    def px(self, x: np.ndarray | float, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        x0, x1 = self.xlim
        y0, y1 = self.ylim
        xp = self.x0 + (np.asarray(x, dtype=float) - x0) / (x1 - x0 or 1.0) * self.w
        yp = self.y0 + (1.0 - (np.asarray(y, dtype=float) - y0) / (y1 - y0 or 1.0)) * self.h
        return xp, yp

    def line(self, x: np.ndarray, y: np.ndarray, colour: Colour, width: float = 1.0,
             alpha: float = 1.0, dash: bool = False) -> int:
        """A polyline, broken at NaN; returns the number of points drawn."""
        xp, yp = self.px(x, y)
        c = rgba(colour, alpha)
        wpx = max(1, round(width * SCALE))
        drawn = 0
        for a, b in _runs(xp, yp):
            xs, ys = decimate(xp[a:b], yp[a:b])
            pts = np.clip(np.column_stack((xs, ys)), -1e6, 1e6)
            drawn += len(pts)
            if len(pts) == 1:
                self.draw.ellipse((pts[0, 0] - wpx, pts[0, 1] - wpx, pts[0, 0] + wpx,
                                   pts[0, 1] + wpx), fill=c)
            elif dash:
                self._dashed(pts, c, wpx)
            else:
                self.draw.line([tuple(p) for p in pts.tolist()], fill=c, width=wpx,
                               joint="curve")
        return drawn

    def _dashed(self, pts: np.ndarray, c: tuple[int, int, int, int], wpx: int) -> None:
        seg = np.hypot(*np.diff(pts, axis=0).T)
        along = np.r_[0.0, np.cumsum(seg)]
        period = 7.0 * SCALE
        marks = np.arange(0.0, along[-1], period)
        xs = np.interp(marks, along, pts[:, 0])
        ys = np.interp(marks, along, pts[:, 1])
        xe = np.interp(marks + 0.6 * period, along, pts[:, 0])
        ye = np.interp(marks + 0.6 * period, along, pts[:, 1])
        for p in zip(xs.tolist(), ys.tolist(), xe.tolist(), ye.tolist(), strict=True):
            self.draw.line(p, fill=c, width=wpx)

    def vband(self, x0: float, x1: float, colour: Colour, alpha: float,
              y_share: tuple[float, float] = (0.0, 1.0)) -> None:
        """A band across the area between x0 and x1 (from y_share[0] to [1] of its height,
        from the bottom), behind the data."""
        a, _ = self.px(x0, 0.0)
        b, _ = self.px(x1, 0.0)
        top = self.y0 + (1.0 - y_share[1]) * self.h
        bottom = self.y0 + (1.0 - y_share[0]) * self.h
        self.back_draw.rectangle((float(a), top, max(float(b), float(a) + 1), bottom),
                                 fill=rgba(colour, alpha))

    def vline(self, x: float, colour: Colour, width: float = 1.0, dash: bool = False) -> None:
        self.line(np.array([x, x]), np.array(self.ylim), colour, width, dash=dash)

    def fill(self, x: np.ndarray, y: np.ndarray, colour: Colour, alpha: float,
             outline: Colour | None = None) -> None:
        xp, yp = self.px(x, y)
        pts = [tuple(p) for p in np.column_stack((xp, yp)).tolist()]
        if len(pts) >= 3:
            self.draw.polygon(pts, fill=rgba(colour, alpha),
                              outline=rgba(outline) if outline else None, width=SCALE)

    def marker(self, x: float, y: float, kind: str, size_px: float, colour: Colour,
               angle_rad: float = 0.0, outline: Colour | None = None) -> None:
        """A marker at data (x, y); for ">" angle_rad is the direction in data axes (ENU)."""
        xp, yp = self.px(x, y)
        marker(self.draw, float(xp), float(yp), kind, size_px * SCALE, rgba(colour), -angle_rad,
               rgba(outline) if outline else None)

    def text(self, x: float, y: float, text: str, size_pt: float = 7,
             colour: Colour = "#333333", anchor: str = "la", dx_px: float = 0.0,
             dy_px: float = 0.0) -> None:
        xp, yp = self.px(x, y)
        self.draw.text((float(xp) + dx_px * SCALE, float(yp) + dy_px * SCALE), text,
                       fill=rgba(colour), anchor=anchor, font=font(size_pt))

    def note(self, text: str) -> None:
        """A message in the middle of the area (a panel without data)."""
        self.draw.text((self.x0 + self.w / 2, self.y0 + self.h / 2), text,
                       fill=rgba("#555555"), anchor="mm", font=font(10))

    def grid(self, xticks: Sequence[float], yticks: Sequence[float]) -> None:
        c = rgba("#000000", 0.12)
        for v in xticks:
            xp, _ = self.px(v, 0.0)
            self.back_draw.line((float(xp), self.y0, float(xp), self.y0 + self.h), fill=c,
                                width=SCALE)
        for v in yticks:
            _, yp = self.px(0.0, v)
            self.back_draw.line((self.x0, float(yp), self.x0 + self.w, float(yp)), fill=c,
                                width=SCALE)

    def ticks(self, xticks: Sequence[float] | None, xlabels: Sequence[str] | None,
              yticks: Sequence[float], ylabels: Sequence[str]) -> None:
        left, _top, _right, bottom = self.rect
        if xticks is not None and xlabels is not None:
            for v, label in zip(xticks, xlabels, strict=True):
                xp, _ = self.px(v, 0.0)
                self.canvas.text(float(xp) / SCALE, bottom + 3, label, 7, anchor="ma")
        for v, label in zip(yticks, ylabels, strict=True):
            _, yp = self.px(0.0, v)
            self.canvas.text(left - 4, float(yp) / SCALE, label, 7, anchor="rm")

    def finish(self) -> None:
        """The frame (after `Canvas.clip`)."""
        left, top, right, bottom = self.rect
        self.canvas.draw.rectangle((left * SCALE, top * SCALE, right * SCALE, bottom * SCALE),
                                   outline=rgba("#444444"), width=SCALE)
