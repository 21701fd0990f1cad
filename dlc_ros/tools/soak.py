"""
Soak run: realtime tracking for a long time with recording (issue 17 item 3).

::

    python -m dlc_ros.tools.soak --minutes 30 --out runs/soak [--weights FILE] [--rate HZ]
                                 [--sample-period 10] [--plot docs/figures/soak.png]

Runs the experiment's tracking session (``experiment --variant tracking
--mode realtime``: sim, controller and recorder as child processes) with
enough lemniscate laps (T = 20 s) for ``--minutes`` of simulated (= wall)
time, optionally at a lower control rate than the experiment's 500 Hz, and,
every ``--sample-period`` s, samples from /proc the resident memory (VmRSS)
and the CPU time of each node process and the size of the MCAP being
written.  Afterwards it reads the
recording for missed cycles (gaps in the ``/joint_states`` stamps: periods
the realtime simulator stepped without publishing because it was late; the
simulator's ``overruns`` counter; joint states the controller did not
answer) and the per-lap tracking error of the report, and writes
DIR/soak.json (every sample and the figures below) and a plot.

Figures it checks (printed PASS/FAIL; exit 1 on a FAIL):

* RSS growth of each node from the end of the warm-up (``--warmup`` s) to the
  end is at most ``--rss-bound`` MiB;
* tracking error does not drift upwards: the median lap RMS |dx| of the
  last quarter of the laps is at most ``--drift-ratio`` x that of the second
  quarter (the first quarter is still learning; medians, so that one lap
  spoiled by a stall of the machine does not decide).  Printed with it: the
  quarter means, the worst lap, and the correlation of the lap RMS with the
  periods the simulator skipped in each lap (the machine's share).
"""

import argparse
import json
import math
import os
import signal
import sys
import threading
import time

import numpy as np

from dlc_ros import contract
from dlc_ros.bench.procfs import cpu_seconds

NODES = {'sim_bridge.sim_node': 'sim', 'dlc_ros.nodes.controller_node': 'controller',
         'dlc_ros.recording.recorder_node': 'recorder'}
LAP_PERIOD = 20.0  # s, the paper's lap period
PAGE = os.sysconf('SC_PAGE_SIZE')


def _read(path):
    try:
        with open(path, encoding='utf-8', errors='replace') as stream:
            return stream.read()
    except OSError:
        return None


def process_table():
    """Return {pid: (ppid, cmdline list)} of every process readable in /proc."""
    out = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        stat = _read(f'/proc/{entry}/stat')
        cmd = _read(f'/proc/{entry}/cmdline')
        if stat is None or cmd is None:
            continue
        fields = stat[stat.rfind(')') + 2:].split()
        out[int(entry)] = (int(fields[1]), cmd.split('\0'))
    return out


def node_processes(root_pid):
    """Return {node name: pid} of the known node processes at or below ``root_pid``."""
    table = process_table()
    found = {}
    for pid, (_, cmd) in table.items():
        chain, p = set(), pid
        while p in table and p not in chain:  # walk up to root_pid
            chain.add(p)
            if p == root_pid:
                break
            p = table[p][0]
        if p != root_pid:
            continue
        for module, name in NODES.items():
            if module in cmd:
                found[name] = pid
    return found


def sample_process(pid):
    """Return (RSS MiB, CPU seconds user+system) of ``pid``, or None when it is gone."""
    cpu, statm = cpu_seconds(pid), _read(f'/proc/{pid}/statm')
    if cpu is None or statm is None:
        return None
    rss = int(statm.split()[1]) * PAGE / 2 ** 20
    return rss, cpu


class Sampler(threading.Thread):
    """Samples RSS and CPU of the nodes under a process and the MCAP size, periodically."""

    def __init__(self, root_pid, mcap, period):
        super().__init__(daemon=True)
        self.root_pid, self.mcap, self.period = root_pid, mcap, period
        self.samples = []
        self.stop = threading.Event()
        self._last = {}

    def run(self):
        t0 = time.monotonic()
        while not self.stop.wait(self.period):
            now = time.monotonic()
            row = {'t': now - t0, 'load': os.getloadavg()[0], 'nodes': {}}
            for name, pid in node_processes(self.root_pid).items():
                s = sample_process(pid)
                if s is None:
                    continue
                rss, cpu = s
                prev = self._last.get(pid)
                pct = None if prev is None else 100.0 * (cpu - prev[1]) / (now - prev[0])
                self._last[pid] = (now, cpu)
                row['nodes'][name] = {'pid': pid, 'rss_mib': rss, 'cpu_s': cpu,
                                      'cpu_pct': pct}
            try:
                row['mcap_bytes'] = os.path.getsize(self.mcap)
            except OSError:
                row['mcap_bytes'] = None
            self.samples.append(row)


def missed_cycles(mcap, lap_start=None, lap_period=None, laps=0):
    """
    Return the missed-cycle figures of a realtime recording.

    The control period is the median /joint_states stamp step.

    ``skipped_periods``: periods the simulator stepped without publishing
    (sum of /joint_states stamp gaps beyond one period), ``gaps``: how many
    such gaps; ``overruns``: the simulator's schedule re-basings (last
    /diagnostics); ``unanswered``: joint states minus commands of the
    controller (each state is answered by one command); ``per_lap_skipped``:
    skipped periods in each lap window (lap_start + k lap_period), to tell
    a lap disturbed by the machine from the learning.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from dlc_ros.recording.reader import iter_messages
    stamps, commands, overruns, ctrl = [], 0, None, {}
    topics = (contract.JOINT_STATES, contract.COMMANDS, contract.DIAGNOSTICS)
    for raw in iter_messages(mcap, topics=topics):
        if raw.topic == contract.COMMANDS:
            commands += 1
            continue
        msg = deserialize_message(raw.data, JointState if raw.topic == contract.JOINT_STATES
                                  else DiagnosticArray)
        if raw.topic == contract.JOINT_STATES:
            stamps.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
            continue
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if st.name.startswith('sim') and 'overruns' in values:
                overruns = int(values['overruns'])
            elif st.name.startswith('dlc_controller'):
                ctrl = values
    diffs = np.diff(np.asarray(stamps))
    period = float(np.median(diffs)) if len(diffs) else 1.0
    steps = np.round(diffs / period).astype(int)
    late = [int(s) - 1 for s in steps if s > 1]
    per_lap = []
    if lap_start is not None and laps:
        lap_of = np.floor((np.asarray(stamps[1:]) - lap_start) / lap_period).astype(int)
        per_lap = [int(np.sum(np.maximum(steps[lap_of == k] - 1, 0))) for k in range(laps)]
    return {'period': period, 'per_lap_skipped': per_lap, 'joint_states': len(stamps),
            'commands': commands,
            'skipped_periods': int(sum(late)), 'gaps': len(late),
            'max_gap_periods': int(max(late) + 1) if late else 1,
            'overruns': overruns, 'unanswered': len(stamps) - commands,
            'controller_counters': {k: v for k, v in ctrl.items()
                                    if k in ('steps', 'watchdog_zeros', 'rejected_dt',
                                             'failed_steps', 'reanswered_states')}}


def per_lap_jacobian(mcap, lap_start, lap_period, laps):
    """
    Return the largest cond(J_hat) of each lap (the learning state's ``cond``), or [].

    The lap RMS can improve until the learned Jacobian goes singular: in
    90 in-process laps (docs/network.md) sigma_min(J_hat) fell 10 % per lap
    from lap 6 while the RMS still fell, and lap 37 collapsed.  The
    condition number shows that drift laps before the error does.
    """
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from dlc_ros.recording.reader import iter_messages
    worst = [0.0] * laps
    index = None
    for raw in iter_messages(mcap, topics=(contract.LEARNING_STATE_STAMPED,)):
        msg = deserialize_message(raw.data, JointState)
        if index is None:
            if 'cond' not in msg.name:
                return []
            index = list(msg.name).index('cond')
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        k = int(math.floor((t - lap_start) / lap_period))
        if 0 <= k < laps:
            worst[k] = max(worst[k], float(msg.position[index]))
    return worst if index is not None else []


def growth(samples, node, warmup):
    """Return (RSS at the end of warm-up, RSS max after it, last RSS) of ``node``, MiB."""
    rows = [(s['t'], s['nodes'][node]['rss_mib']) for s in samples if node in s['nodes']]
    after = [r for t, r in rows if t >= warmup]
    if not after:
        return None
    return after[0], max(after), after[-1]


def lap_drift(rms):
    """
    Return {median, mean} of the lap RMS (m) over the second and the last quarter of laps.

    The medians carry the check: one lap spoiled by a stall of the machine
    (a lap at 32 mm among 2 mm ones in a loaded run) moves the mean of a
    quarter, not its median; a learning that drifts moves both.
    """
    rms = np.asarray(rms, dtype=float)
    n = len(rms)
    q = max(1, n // 4)
    second, last = (rms[:1], rms[-1:]) if n < 4 else (rms[q:2 * q], rms[n - q:])
    return {'second_median': float(np.median(second)), 'last_median': float(np.median(last)),
            'second_mean': float(np.mean(second)), 'last_mean': float(np.mean(last))}


def load_correlation(result):
    """Return the correlation of the per-lap RMS with the per-lap skipped periods, or None."""
    skipped = result['missed'].get('per_lap_skipped') or []
    rms = result['laps'][:len(skipped)]
    if len(rms) < 3 or np.std(skipped[:len(rms)]) == 0 or np.std(rms) == 0:
        return None
    return float(np.corrcoef(rms, skipped[:len(rms)])[0, 1])


def plot(result, path):
    """Write the four-panel soak figure to ``path``."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    samples = result['samples']
    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    for node in ('sim', 'controller', 'recorder'):
        t = [s['t'] / 60 for s in samples if node in s['nodes']]
        ax[0, 0].plot(t, [s['nodes'][node]['rss_mib'] for s in samples if node in s['nodes']],
                      label=node)
        pts = [(s['t'] / 60, s['nodes'][node]['cpu_pct']) for s in samples
               if node in s['nodes'] and s['nodes'][node]['cpu_pct'] is not None]
        if pts:
            ax[0, 1].plot(*zip(*pts), label=node)
    ax[0, 0].set(xlabel='wall time, min', ylabel='RSS, MiB', title='resident memory per node')
    ax[0, 1].set(xlabel='wall time, min', ylabel='CPU, % of one core',
                 title=f'CPU per node (load avg {result["load_mean"]:.2f})')
    sizes = [(s['t'] / 60, s['mcap_bytes'] / 2 ** 20) for s in samples if s['mcap_bytes']]
    if sizes:
        ax[1, 0].plot(*zip(*sizes))
    ax[1, 0].set(xlabel='wall time, min', ylabel='MiB', title='MCAP size')
    laps = result['laps']
    ax[1, 1].plot(range(1, len(laps) + 1), [v * 1e3 for v in laps], 'o-', ms=3, label='RMS')
    ax[1, 1].plot(range(1, len(laps) + 1), [v * 1e3 for v in result['laps_max']], '.',
                  ms=3, label='max')
    ax[1, 1].set(xlabel='lap', ylabel='|dx|, mm', title='tracking error per lap',
                 yscale='log')
    if result.get('laps_max_cond'):
        twin = ax[1, 1].twinx()
        twin.plot(range(1, len(result['laps_max_cond']) + 1), result['laps_max_cond'], 'r-',
                  lw=1, label='max cond(J_hat)')
        twin.set(ylabel='max cond(J_hat) per lap', yscale='log')
        twin.legend(loc='upper right')
    for a in ax.flat:
        a.grid(alpha=0.3)
    ax[0, 0].legend()
    ax[1, 1].legend()
    fig.suptitle(f'soak: {result["minutes"]:.0f} min realtime tracking with recording')
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def build_parser():
    """Return the command-line parser of the soak run."""
    p = argparse.ArgumentParser(prog='soak', description=__doc__.split('\n\n')[0])
    p.add_argument('--minutes', type=float, default=30.0, help='laps time, min (default 30)')
    p.add_argument('--out', default='runs/soak', help='run folder (default runs/soak)')
    p.add_argument('--weights', help='pre-trained weights (default: DIR/pretrained.npz, made '
                   'on first use)')
    p.add_argument('--rate', type=float, default=500.0,
                   help='control rate, Hz (simulator publish_rate and the controller\'s '
                   'control_period; default 500 as the experiment)')
    p.add_argument('--sample-period', type=float, default=10.0, help='s between samples')
    p.add_argument('--warmup', type=float, default=120.0,
                   help='s of wall time before RSS growth is measured (default 120)')
    p.add_argument('--rss-bound', type=float, default=20.0,
                   help='allowed RSS growth after warm-up per node, MiB (default 20)')
    p.add_argument('--drift-ratio', type=float, default=1.2,
                   help='allowed last-quarter / second-quarter lap RMS ratio (default 1.2)')
    p.add_argument('--plot', help='figure to write (default DIR/soak.png)')
    return p


def run(args, log=print):
    """Run the realtime tracking session with sampling; return (sampler, spec, wall s)."""
    from dlc_ros.core.weights_io import read_weights
    from dlc_ros.ros.domain import ros_domain
    from dlc_ros.tools import experiment as exp
    from dlc_ros.tools.experiment_session import run_session
    laps = max(1, math.ceil(args.minutes * 60.0 / LAP_PERIOD))
    xargs = exp.build_parser().parse_args(  # the experiment's defaults for the rest
        ['--variant', 'tracking', '--mode', 'realtime', '--laps', str(laps), '--period',
         str(LAP_PERIOD), '--out', args.out] + (['--weights', args.weights] if args.weights
                                                else []))
    weights = exp.ensure_weights(xargs, log)
    plan = exp.make_plan(LAP_PERIOD, laps)
    num_modules = len(read_weights(weights)[0]['hidden_sizes']) - 1
    spec = exp.session_spec(xargs, 'tracking', weights, plan, num_modules)
    spec['sim_ros_args'] += ['-p', f'publish_rate:={float(args.rate)!r}']
    spec['controller_ros_args'] += ['-p', f'control_period:={1.0 / args.rate:.9g}']
    log(f'soak: {laps} laps of {LAP_PERIOD:g} s realtime at {args.rate:g} Hz '
        f'(~{(spec["end"]) / 60:.1f} min); run folder {spec["run_dir"]}')
    sampler = Sampler(os.getpid(), spec['mcap'], args.sample_period)
    sampler.start()
    t0 = time.monotonic()
    try:
        with ros_domain():
            run_session(spec, log)
    finally:
        sampler.stop.set()
        sampler.join()
    return sampler, spec, time.monotonic() - t0


def main(argv=None):
    """Run the soak; return 0 when every check passes."""
    from dlc_ros.report.cli import run_report
    args = build_parser().parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    # started in the background, SIGINT may be ignored (inherited by the nodes): restore it
    signal.signal(signal.SIGINT, signal.default_int_handler)

    def log(text):
        print(text, flush=True)

    try:
        sampler, spec, wall = run(args, log)
    except (RuntimeError, OSError, ValueError) as exc:
        print(f'soak: error: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('soak: interrupted', file=sys.stderr)
        return 130
    log('soak: writing the report ...')
    report = run_report(spec['mcap'], spec['run_dir'])
    mcap = spec['mcap']
    result = {'minutes': spec['end'] / 60.0, 'rate_hz': args.rate, 'wall_seconds': wall,
              'laps_run': len(report['laps']), 'samples': sampler.samples,
              'load_mean': float(np.mean([s['load'] for s in sampler.samples] or [0.0])),
              'laps': [lap['tracking']['rms_norm'] for lap in report['laps']],
              'laps_max': [lap['tracking']['max_norm'] for lap in report['laps']],
              'laps_max_cond': per_lap_jacobian(mcap, spec['lap_start'], LAP_PERIOD,
                                                len(report['laps'])),
              'missed': missed_cycles(mcap, spec['lap_start'], LAP_PERIOD,
                                      len(report['laps'])), 'checks': {}}
    ok = True
    for node in ('sim', 'controller', 'recorder'):
        g = growth(sampler.samples, node, args.warmup)
        if g is None:
            continue
        cpu = [s['nodes'][node]['cpu_pct'] for s in sampler.samples
               if node in s['nodes'] and s['nodes'][node]['cpu_pct'] is not None]
        passed = g[1] - g[0] <= args.rss_bound
        ok &= passed
        result['checks'][f'rss_{node}'] = dict(
            start_mib=g[0], max_mib=g[1], end_mib=g[2], growth_mib=g[1] - g[0],
            bound_mib=args.rss_bound, cpu_pct_mean=float(np.mean(cpu)) if cpu else None,
            passed=passed)
    d = lap_drift(result['laps'])
    ratio = d['last_median'] / d['second_median']
    drift_ok = ratio <= args.drift_ratio
    ok &= drift_ok
    result['checks']['lap_drift'] = dict(d, ratio=ratio, bound=args.drift_ratio,
                                         worst_lap=int(np.argmax(result['laps'])) + 1,
                                         worst_lap_rms=float(np.max(result['laps'])),
                                         load_correlation=load_correlation(result),
                                         passed=drift_ok)
    sizes = [(s['t'], s['mcap_bytes']) for s in sampler.samples if s['mcap_bytes']]
    if len(sizes) > 1:
        result['mcap_mib_per_minute'] = ((sizes[-1][1] - sizes[0][1]) / 2 ** 20
                                         / ((sizes[-1][0] - sizes[0][0]) / 60.0))
    result['mcap_final_mib'] = os.path.getsize(mcap) / 2 ** 20
    with open(os.path.join(args.out, 'soak.json'), 'w', encoding='utf-8') as f:
        json.dump(result, f, indent=1)
    plot(result, args.plot or os.path.join(args.out, 'soak.png'))
    for line in summary_lines(result):
        print(line)
    return 0 if ok else 1


def summary_lines(result):
    """Return the printed soak summary."""
    lines = [f'soak: {result["laps_run"]} laps, {result["wall_seconds"] / 60:.1f} min wall, '
             f'load average {result["load_mean"]:.2f}']
    for name, c in result['checks'].items():
        if name.startswith('rss_'):
            lines.append(f'  {name[4:]:<10} RSS {c["start_mib"]:.1f} -> max {c["max_mib"]:.1f}'
                         f' MiB (growth {c["growth_mib"]:+.1f}, bound {c["bound_mib"]:g}), '
                         f'CPU {c["cpu_pct_mean"] or 0:.1f} % '
                         f'{"PASS" if c["passed"] else "FAIL"}')
    d = result['checks']['lap_drift']
    corr = d['load_correlation']
    lines.append(f'  laps: median RMS |dx| 2nd quarter {d["second_median"] * 1e3:.3f} mm, last '
                 f'quarter {d["last_median"] * 1e3:.3f} mm (ratio {d["ratio"]:.2f}, bound '
                 f'{d["bound"]:g}; means {d["second_mean"] * 1e3:.3f} and '
                 f'{d["last_mean"] * 1e3:.3f} mm) {"PASS" if d["passed"] else "FAIL"}')
    lines.append(f'  worst lap {d["worst_lap"]}: {d["worst_lap_rms"] * 1e3:.3f} mm; '
                 'correlation of lap RMS with skipped periods per lap '
                 f'{"n/a" if corr is None else f"{corr:.2f}"}')
    cond = result.get('laps_max_cond') or []
    if cond:
        q = max(1, len(cond) // 4)
        lines.append(f'  largest cond(J_hat) per lap: first {cond[0]:.4g}, 2nd quarter median '
                     f'{float(np.median(cond[q:2 * q] or cond)):.4g}, last quarter median '
                     f'{float(np.median(cond[-q:])):.4g}, max {max(cond):.4g} (lap '
                     f'{int(np.argmax(cond)) + 1})')
    lines.append(f'  MCAP {result["mcap_final_mib"]:.1f} MiB, '
                 f'{result.get("mcap_mib_per_minute", float("nan")):.2f} MiB/min')
    lines.append(f'  missed cycles: {json.dumps(result["missed"])}')
    return lines


if __name__ == '__main__':
    sys.exit(main())
