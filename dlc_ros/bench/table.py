"""Plain-text tables of the benchmark figures (also usable as Markdown)."""


def _cell(v, fmt):
    if v is None:
        return 'n/a'
    if isinstance(v, str):
        return v
    return format(v, fmt)


def render(headers, rows, formats):
    """Return a Markdown table: headers (k,), rows of k values, formats (k,) format specs."""
    cells = [[_cell(v, f) for v, f in zip(row, formats)] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h)
              for i, h in enumerate(headers)]
    lines = ['| ' + ' | '.join(h.ljust(w) for h, w in zip(headers, widths)) + ' |',
             '|' + '|'.join('-' * (w + 2) for w in widths) + '|']
    lines += ['| ' + ' | '.join(c.rjust(w) if i else c.ljust(w)
                                for i, (c, w) in enumerate(zip(r, widths))) + ' |'
              for r in cells]
    return '\n'.join(lines)


def tracking_table(rows):
    """Return the tracking table (one row per controller and trajectory)."""
    headers = ('trajectory / controller', 'last-lap RMS mm', 'last-lap max mm',
               'reach 2 mm s', 'stay < 2 mm s', 'peak qdot rad/s', 'damped', 'scaled',
               'ERROR steps')
    data = [(f'{r["trajectory"]} / {r["controller"]}'
             + (' (diverged)' if r['diverged'] else ''),
             r['last_lap_rms_mm'], r['last_lap_max_mm'], r['reach_s'], r.get('settle_s'),
             r['peak_joint_speed'],
             r['damped_steps'], r['scaled_steps'], r['error_steps']) for r in rows]
    return render(headers, data, ('s', '.3f', '.3f', '.2f', '.2f', '.3f', 'd', 'd', 'd'))


def core_table(core):
    """Return the per-step compute time table: both kernels side by side, numba / numpy."""
    def cells(figs):
        a, b = figs.get('numpy'), figs.get('numba')
        ratio = b['median_us'] / a['median_us'] if a and b else None
        return [f[k] if f else None for f in (a, b) for k in ('median_us', 'p99_us')] + [
            ratio] + [f.get(k) if f else None for f in (a, b)
                      for k in ('cpu_median_us', 'cpu_p99_us')]

    rows = [[name] + cells(figs) for name, figs in core['controllers'].items()]
    step = core.get('core_step')
    if isinstance(step, dict):
        rows += [[f'core_step.run ({v})'] + cells(figs) for v, figs in step.items()]
    text = render(('controller step', 'numpy median us', 'numpy p99 us', 'numba median us',
                   'numba p99 us', 'numba / numpy', 'numpy CPU median / p99 us', '',
                   'numba CPU median / p99 us', ''), rows,
                  ('s', '.1f', '.1f', '.1f', '.1f', '.3f', '.1f', '.1f', '.1f', '.1f'))
    refs = [[name] + [figs['numba'].get(k) for k in (
        'median_us', 'kernel_median_us', 'empty_median_us', 'python_median_us')]
        + [figs['numba']['median_us'] - figs['numba']['kernel_median_us'],
           figs['numba']['kernel_median_us'] / figs['numba']['median_us']]
        for name, figs in core['controllers'].items()
        if 'kernel_median_us' in figs.get('numba', {})]
    if refs:
        text += '\n\nThe numba step against references timed in the same loop (medians, us):\n'
        text += render(('controller step', 'numba step', 'kernel call alone',
                        'empty numba call, same arguments', 'empty Python call',
                        'Python around the kernel', 'kernel / step'), refs,
                       ('s', '.1f', '.1f', '.2f', '.2f', '.1f', '.2f'))
    if 'loadavg' in core:
        text += '\nload average (1, 5, 15 min) at the end: ' + ', '.join(
            f'{v:.2f}' for v in core['loadavg'])
    return text
