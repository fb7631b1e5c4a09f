"""The report of an identification: one self-contained HTML page (inline SVG, no script, no network).

:func:`report_html` renders, for a result of phantom_pin.identification.identify_records and the records it was
fitted on (and any held-out records):

- the parameters with their standard deviations, precision and excitation (the result's table), the friction
  model's extra parameters, the set-up;
- the diagnostics (phantom_pin.identification.diagnostics): per joint the residual against the noise floor, the
  whiteness ratio, the structure tests' p-values, and the mismatches found;
- the validation (held-out and k-fold errors, the model comparison if given);
- figures per joint: predicted against measured filtered torque along the record (the fitted equations, and the
  held-out ones), the residual's histogram with the normal density of the noise floor, and the residual against
  the joint's velocity (structure around the zero crossings shows there).

Numbers are SI (torques plotted in mN m). Written by ``phantom-description identify ... --report FILE.html``.
"""

from __future__ import annotations

import html
import math

import numpy as np

__all__ = ["report_html"]

_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#7f7f7f")
_W, _H = 430, 220
_M = (46, 12, 22, 34)  # left, right, top, bottom margins [px]


def _ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo]
    step = 10 ** math.floor(math.log10((hi - lo) / n))
    for m in (1, 2, 5, 10):
        if (hi - lo) / (m * step) <= n:
            step *= m
            break
    start = math.ceil(lo / step) * step
    return [start + k * step for k in range(int((hi - start) / step + 1e-9) + 1)]


def _fmt(v: float) -> str:
    return f"{v:.3g}" if v != 0 else "0"


class _Axes:
    def __init__(self, xlim, ylim, title: str, xlabel: str, ylabel: str):
        x0, x1 = xlim
        y0, y1 = ylim
        if x1 <= x0:
            x1 = x0 + 1.0
        if y1 <= y0:
            y0, y1 = y0 - 1.0, y1 + 1.0
        self.x0, self.x1, self.y0, self.y1 = float(x0), float(x1), float(y0), float(y1)
        self.title, self.xlabel, self.ylabel = title, xlabel, ylabel
        self.body: list[str] = []

    def X(self, x):
        return _M[0] + (np.asarray(x, float) - self.x0) / (self.x1 - self.x0) * (_W - _M[0] - _M[1])

    def Y(self, y):
        return _H - _M[3] - (np.asarray(y, float) - self.y0) / (self.y1 - self.y0) * (_H - _M[2] - _M[3])

    def line(self, x, y, color, width=1.0):
        x, y = np.asarray(x, float), np.asarray(y, float)
        ok = np.isfinite(x) & np.isfinite(y)
        if ok.sum() < 2:
            return
        pts = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(self.X(x[ok]), self.Y(np.clip(y[ok], self.y0, self.y1))))
        self.body.append(f'<polyline fill="none" stroke="{color}" stroke-width="{width}" points="{pts}"/>')

    def points(self, x, y, color, r=1.2):
        x, y = np.asarray(x, float), np.asarray(y, float)
        ok = np.isfinite(x) & np.isfinite(y) & (y >= self.y0) & (y <= self.y1)
        self.body += [f'<circle cx="{a:.1f}" cy="{b:.1f}" r="{r}" fill="{color}" fill-opacity="0.5"/>'
                      for a, b in zip(self.X(x[ok]), self.Y(y[ok]))]

    def bars(self, edges, counts, color):
        for a, b, c in zip(edges[:-1], edges[1:], counts):
            if c <= 0:
                continue
            xa, xb, yt, yb = self.X(a), self.X(b), self.Y(c), self.Y(0.0)
            self.body.append(f'<rect x="{xa:.1f}" y="{yt:.1f}" width="{max(xb - xa - 0.5, 0.5):.1f}" '
                             f'height="{yb - yt:.1f}" fill="{color}" fill-opacity="0.6"/>')

    def svg(self, legend: list[tuple[str, str]] = ()) -> str:
        out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{_W}" height="{_H}" viewBox="0 0 {_W} {_H}" '
               'font-family="sans-serif" font-size="10">',
               f'<rect x="{_M[0]}" y="{_M[2]}" width="{_W - _M[0] - _M[1]}" height="{_H - _M[2] - _M[3]}" '
               'fill="none" stroke="#999"/>',
               f'<text x="{_W / 2:.0f}" y="13" text-anchor="middle" font-weight="bold">{html.escape(self.title)}</text>',
               f'<text x="{_W / 2:.0f}" y="{_H - 3}" text-anchor="middle">{html.escape(self.xlabel)}</text>',
               f'<text x="10" y="{_H / 2:.0f}" text-anchor="middle" transform="rotate(-90 10 {_H / 2:.0f})">'
               f'{html.escape(self.ylabel)}</text>']
        for t in _ticks(self.x0, self.x1):
            x = float(self.X(t))
            out.append(f'<line x1="{x:.1f}" y1="{_H - _M[3]}" x2="{x:.1f}" y2="{_H - _M[3] + 3}" stroke="#999"/>'
                       f'<text x="{x:.1f}" y="{_H - _M[3] + 13}" text-anchor="middle">{_fmt(t)}</text>')
        for t in _ticks(self.y0, self.y1):
            y = float(self.Y(t))
            out.append(f'<line x1="{_M[0] - 3}" y1="{y:.1f}" x2="{_M[0]}" y2="{y:.1f}" stroke="#999"/>'
                       f'<text x="{_M[0] - 5}" y="{y + 3:.1f}" text-anchor="end">{_fmt(t)}</text>')
        out += self.body
        for k, (label, color) in enumerate(legend):
            y = _M[2] + 12 + 12 * k
            out.append(f'<line x1="{_W - _M[1] - 110}" y1="{y - 3}" x2="{_W - _M[1] - 96}" y2="{y - 3}" '
                       f'stroke="{color}" stroke-width="2"/><text x="{_W - _M[1] - 92}" y="{y}">{html.escape(label)}</text>')
        out.append("</svg>")
        return "".join(out)


def _thin(n: int, most: int) -> np.ndarray:
    return np.arange(n) if n <= most else np.linspace(0, n - 1, most).round().astype(int)


def _series(result, records):
    """Per record: (times (m,), measured (m, 3), predicted (m, 3), keep (m, 3), dtheta (m, 3)), filtered as the fit."""
    from .estimation import residuals

    out = []
    for times, theta, tau in records:
        r = residuals(result, times, theta, tau)
        out.append((r.times, r.measured, r.predicted, r.keep, r.dtheta))
    return out


def _figures(result, records, label: str) -> list[str]:
    series = _series(result, records)
    t = np.concatenate([s[0] for s in series])
    meas = np.vstack([s[1] for s in series])
    pred = np.vstack([s[2] for s in series])
    keep = np.vstack([s[3] for s in series])
    vel = np.vstack([s[4] for s in series])
    d = result.diagnostics
    figs = []
    for i in range(3):
        m, p = 1e3 * meas[:, i], 1e3 * pred[:, i]
        r = np.where(keep[:, i], m - p, np.nan)
        lo, hi = float(np.nanmin(np.r_[m, p])), float(np.nanmax(np.r_[m, p]))
        ax = _Axes((t.min(), t.max()), (lo, hi), f"joint {i + 1}: {label}, filtered torque", "t [s]", "mN m")
        k = _thin(t.size, 1500)
        ax.line(t[k], m[k], _COLORS[3], 1.0)
        ax.line(t[k], p[k], _COLORS[0], 1.0)
        figs.append(ax.svg([("measured", _COLORS[3]), ("identified model", _COLORS[0])]))
        rr = r[np.isfinite(r)]
        if rr.size:
            lim = float(np.percentile(np.abs(rr), 99.5)) * 1.1 or 1.0
            edges = np.linspace(-lim, lim, 41)
            counts, _ = np.histogram(np.clip(rr, -lim, lim), edges)
            ax = _Axes((-lim, lim), (0.0, 1.15 * max(counts.max(), 1)), f"joint {i + 1}: {label}, residual",
                       "measured - model [mN m]", "equations")
            ax.bars(edges, counts, _COLORS[0])
            legend = [("residual", _COLORS[0])]
            if d is not None and np.isfinite(d.noise_floor[i]) and d.noise_floor[i] > 0:
                s = 1e3 * d.noise_floor[i]
                xs = np.linspace(-lim, lim, 200)
                ax.line(xs, rr.size * (edges[1] - edges[0]) * np.exp(-0.5 * (xs / s) ** 2) / (s * np.sqrt(2 * np.pi)),
                        _COLORS[1], 1.5)
                legend.append(("noise floor (normal)", _COLORS[1]))
            figs.append(ax.svg(legend))
            v = vel[:, i][np.isfinite(r)]
            vm = float(np.max(np.abs(v))) or 1.0
            ax = _Axes((-vm, vm), (-lim, lim), f"joint {i + 1}: {label}, residual against speed",
                       "dtheta [rad/s]", "mN m")
            k = _thin(rr.size, 2500)
            ax.points(v[k], rr[k], _COLORS[2])
            figs.append(ax.svg())
    return figs


def _table(rows: list[list[str]], head: list[str]) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{b}</table>"


def report_html(result, records, *, held_out=None, comparison=None, title: str = "Identification report",
                source: str = "") -> str:
    """The report page (module docstring) as a string: ``result`` of identify_records on ``records`` (the list of
    (times, theta, tau) it was fitted on), ``held_out`` records, ``comparison`` (validation.ModelComparison)."""
    from phantom_pin.base_parameters import BASE_NAMES

    parts = [f"<h1>{html.escape(title)}</h1>"]
    if source:
        parts.append(f"<p>Data: {html.escape(source)}</p>")
    parts.append(f"<p>Friction model <b>{html.escape(result.friction_model)}</b>, method {html.escape(result.method)}, "
                 f"mounting {html.escape(result.mounting)}"
                 + (f", payload {html.escape(result.payload.name)} {result.payload.mass:.4g} kg at "
                    f"{np.round(result.payload.com, 4).tolist()} m" if result.payload is not None else "")
                 + f"; {result.n_records} record(s) at {result.rate:.6g} Hz, bandwidth {result.bandwidth:.3g} Hz, "
                 f"cut-off {result.cutoff:.3g} Hz, {result.n_equations} equations "
                 f"({100 * result.excluded_fraction:.0f} % dropped near zero speed), condition number "
                 f"{result.condition_number:.3g}, relative residual {100 * result.relative_residual:.2f} %.</p>")
    rows = []
    for k, n in enumerate(BASE_NAMES):
        rows.append([n, f"{result.base[k]:.6e}", f"{result.std[k]:.3e}",
                     f"{result.std_iid[k]:.3e}" if result.std_iid is not None else "",
                     f"{100 * result.rsd[k]:.3f}", "yes" if result.precise is not None and result.precise[k] else "no",
                     f"{result.vif[k]:.2f}" if result.vif is not None else "",
                     "yes" if result.well_excited[k] else "no"])
    parts.append("<h2>Base parameters</h2>" + _table(rows, ["name", "estimate (SI)", "std (Newey-West)", "std (white)",
                                                           "rsd %", "precise", "VIF", "well excited"]))
    if result.friction_model != "coulomb-viscous":
        frows = []
        for name in ("breakaway", "stribeck_velocity", "stribeck_shape"):
            v, s = getattr(result, name), result.friction_std.get(name)
            frows.append([name] + [f"{a:.5g} +- {b:.2g}" for a, b in zip(v, s)])
        if result.ripple_cos is not None:
            amp = np.hypot(result.ripple_cos, result.ripple_sin)
            frows.append(["ripple amplitude [N m]"] + [" ".join(f"{a:.3g}" for a in row) for row in amp])
        parts.append("<h2>Friction beyond eq. (11)</h2>" + _table(frows, ["parameter", "joint 1", "joint 2", "joint 3"]))
    d = result.diagnostics
    if d is not None:
        drows = []
        for i in range(3):
            s = d.structure
            drows.append([f"joint {i + 1}", f"{1e3 * d.residual_rms[i]:.3g}", f"{1e3 * d.noise_floor[i]:.3g}",
                          f"{d.floor_ratio[i]:.2f}", f"{d.correlation_ratio[i]:.2f}",
                          f"{s['low-speed friction'][i]['p']:.2g}", f"{s['velocity'][i]['p']:.2g}",
                          f"{s['position'][i]['p']:.2g}"])
        parts.append("<h2>Diagnostics</h2>" + _table(drows, [
            "", "residual [mN m]", "noise floor [mN m]", "ratio", "correlation ratio", "p low-speed", "p velocity",
            "p position"]))
        if d.mismatches:
            parts.append("<ul>" + "".join(f"<li><b>{html.escape(j)} ({html.escape(c)})</b>: {html.escape(m)}</li>"
                                          for j, c, m in d.mismatches) + "</ul>")
        else:
            parts.append("<p>No model mismatch found: the residuals are at the noise floor, white and without "
                         "structure against velocity or position.</p>")
    v = result.validation or {}
    vrows = []
    if "held_out" in v:
        h = v["held_out"]
        vrows.append([f"held-out ({h['records']} record(s))", f"{100 * h['relative_rms']:.3f}",
                      " ".join(f"{100 * e:.3f}" for e in h["relative_rms_joint"]), f"{100 * h['relative_rms_all']:.3f}"])
    if "kfold" in v:
        k = v["kfold"]
        vrows.append([f"{k['folds']}-fold in time", f"{100 * k['relative_rms']:.3f}",
                      " ".join(f"{100 * e:.3f}" for e in k["relative_rms_joint"]), ""])
    if vrows:
        parts.append("<h2>Validation</h2>" + _table(vrows, ["", "torque error %", "per joint %", "all samples %"]))
    if comparison is not None:
        crows = [[m, str(comparison.parameters[m]), f"{100 * comparison.errors[m]:.3f}",
                  ", ".join(comparison.warnings[m]) or "none", "recommended" if m == comparison.recommended else ""]
                 for m in comparison.results]
        parts.append(f"<h2>Friction models compared ({html.escape(comparison.basis)})</h2>"
                     + _table(crows, ["model", "parameters", "error %", "mismatch warnings", ""]))
    parts.append("<h2>Figures: the fitted records</h2><div class='figs'>" + "".join(_figures(result, records, "fit"))
                 + "</div>")
    if held_out:
        parts.append("<h2>Figures: the held-out records</h2><div class='figs'>"
                     + "".join(_figures(result, held_out, "held-out")) + "</div>")
    style = ("body{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em}table{border-collapse:collapse;"
             "margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;font-size:12px;text-align:right}"
             ".figs{display:flex;flex-wrap:wrap;gap:6px}")
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{style}</style></head><body>\n" + "\n".join(parts) + "\n</body></html>\n")
