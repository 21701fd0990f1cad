"""
Run the paper's experiment in simulation (executable ``experiment``).

::

    experiment [--variant region|tracking|both] [--laps N] [--period T] [--out DIR]
               (default DIR: a new runs/<UTC time>, runs/latest links to it)
               [--robot ur5e|panda]
               [--mode lockstep|realtime] [--weights FILE] [--no-learning] [--config YAML]
               [--condition ideal|camera|tool|camera+tool]
               [--kp-ramp-start lemniscate|plan] [--recording tap|dds]

Section 4 of Matsuno and Cheah, end to end over ROS 2: pre-train near home
(``pretrain``, cached as DIR/pretrained.npz), then per variant start the
simulator, the controller (config/<variant>.yaml with
config/experiment_<variant>.yaml on top, from share/dlc_ros; loading the
weights) and the recorder as separate processes, publish the desired
trajectory home -> initial position -> lemniscate laps, record every contract
topic to DIR/<variant>/run.mcap, stop, and write the report
(DIR/<variant>/metrics.json and figures).  Child logs: DIR/<variant>/logs/.
DIR/summary.json and the printed table summarise all variants (the last
lap, then RMS / max |dx| and the share within 1.1 b of every lap).

k_p ramp clock (``--kp-ramp-start``, region control only; tracking control
has k_p = 10 fixed): ``lemniscate`` (default) is the paper's t/T read on
the lemniscate clock (the controller's kp_ramp_start_time =
Plan.shape_start): k_p = k_0 = 0.01 when the first lap starts, k_T = 10
after T.  The paper has no moves under the controller before its lap; on
the 15 s of moves here k_p is the controller's ``kp_before_ramp``, kp_final
in config/region.yaml (held at k_0 instead, the error grew to 40-70 mm on the
way and region control lost the arm; docs/gains.md).  ``plan`` starts the
ramp with the trajectory at home, so k_p is 8.4 when the lemniscate starts.

``--recording`` (default ``tap``): the controller and the simulator record
their per-step topics in-process (``record_tap``, dlc_ros.recording.tap)
and the recorder merges those spools into DIR/<variant>/run.mcap at its
stop (the spools are deleted after a clean merge); it subscribes only the
other topics (/diagnostics, markers, trajectory, /rosout).  Same recording,
a faster lockstep run: every per-step topic over DDS costs each node a
write to the recorder's process per step (docs/realtime.md).  ``dds``
records every topic over DDS, as before.

``--robot`` (default ``ur5e``, the paper's arm) picks the robot description
(dlc_ros.robots): the simulator and the controller get
config/robot_<name>.yaml (joint names, controlled joints) when the arm is not
the default, pre-training runs near that arm's home, and the paper's initial
position and lemniscate are moved by its ``experiment_offset`` into its
workspace (the shape, size and timing are the paper's).
"""

import argparse
import json
import os
import signal
import sys
import time

import numpy as np

from dlc_ros.bench import conditions
from dlc_ros.cli import parse
from dlc_ros.core.weights_io import read_weights, WeightsFileError
from dlc_ros.ros.domain import ros_domain
from dlc_ros.tools import experiment_summary as summ
from dlc_ros.resources import config_file, ResourceError
from dlc_ros import experiment_config
from dlc_ros.tools.children import ChildError
from dlc_ros.tools.experiment_condition import condition_args
from dlc_ros.tools.run_dirs import new_run_dir
from dlc_ros.trajectory import compose, shapes
from dlc_ros import robots

START = 4.0  # s of simulated time before the trajectory starts (recorder discovery)
TAIL = 0.5  # s recorded after the last point
RATE = 100.0  # Hz, trajectory points
MOVE = 5.0  # s, initial position -> c + r1
# s, home -> initial position: 0.79 m through joint space the network was not trained on;
# over 5 s (0.3 m/s peak) region control could leave its bound and trip the command guard
START_MOVE = 10.0
#: s of wall time, the simulator's lockstep_timeout and the controller's watchdog in lockstep:
#: below the session's 30 s stall limit, above any stall of a loaded machine seen here
LOCKSTEP_WATCHDOG = 25.0


def config_paths(variant):
    """Return the experiment's controller params files of ``variant`` (later wins)."""
    return experiment_config.params_files(variant)


def robot_params_files(robot):
    """Return the params files of ``robot`` for sim and controller ([] for the default arm)."""
    robots.get(robot)
    return [] if robot == robots.DEFAULT_ROBOT else [config_file(f'robot_{robot}.yaml')]


def make_plan(period, laps, robot=robots.DEFAULT_ROBOT):
    """Return the Plan: home -> initial position -> c + r1 -> ``laps`` laps of ``period`` s."""
    arm = robots.get(robot)
    offset = np.asarray(arm.experiment_offset, dtype=float)
    return compose.lemniscate_plan(
        period, laps, RATE, centre=shapes.PAPER_CENTRE + offset,
        initial_position=shapes.PAPER_INITIAL_POSITION + offset,
        approach_duration=MOVE, start_position=arm.tool0_position(arm.home),
        start_duration=START_MOVE)


def ensure_weights(args, log):
    """Return the weights file: --weights, DIR/pretrained.npz if valid, else pre-train it."""
    if args.weights:
        read_weights(args.weights)  # refuse a bad file before anything starts
        return os.path.abspath(args.weights)
    name = 'pretrained.npz' if args.robot == robots.DEFAULT_ROBOT else \
        f'pretrained_{args.robot}.npz'
    path = os.path.abspath(os.path.join(args.out, name))
    if os.path.exists(path):
        try:
            read_weights(path)
            log(f'experiment: reusing pre-trained weights {path}')
            return path
        except WeightsFileError as exc:
            log(f'experiment: {exc}; pre-training again')
    from dlc_ros.tools.pretrain_cli import build_weights, load_config, summary_lines
    config = load_config(args.config) if args.config else None
    s = build_weights(path, config=config, log=log, robot=args.robot)
    for line in summary_lines(s):
        log(f'pretrain: {line}')
    with open(os.path.join(args.out, 'pretrain.json'), 'w', encoding='utf-8') as stream:
        json.dump(s, stream, indent=2)
    return path


def session_spec(args, variant, weights, plan, num_modules):
    """Return the run_session spec of one variant."""
    from dlc_ros.contract import contract_topics
    from dlc_ros.recording.tap import tapped_topics
    run_dir = os.path.abspath(os.path.join(args.out, variant))
    os.makedirs(run_dir, exist_ok=True)
    mcap = os.path.join(run_dir, 'run.mcap')
    # callers without the option (soak: it watches the MCAP grow) record over DDS
    tap = getattr(args, 'recording', 'dds') == 'tap'
    taps = {k: os.path.join(run_dir, f'{k}.tap') for k in ('controller', 'sim')} if tap else {}
    for stale in (mcap, *taps.values()):
        if os.path.exists(stale):
            os.remove(stale)
    lap_start = START + plan.shape_start
    meta = dict(lap_start=f'{lap_start:.9f}', lap_period=f'{args.period:g}',
                laps=str(args.laps), variant=variant, bound='0.001',
                trajectory_start=f'{START:.9f}', learning=str(not args.no_learning).lower(),
                mode=args.mode, weights=weights, robot=args.robot)
    cond_meta, cond_ctrl, cond_sim, events = condition_args(args.condition, lap_start,
                                                            args.period)
    meta.update(cond_meta)
    robot_files = robot_params_files(args.robot)
    ctrl = [arg for path in config_paths(variant) + robot_files
            for arg in ('--params-file', path)]
    if args.config:
        ctrl += ['--params-file', os.path.abspath(args.config)]
    ctrl += ['-p', 'use_sim_time:=true', '-p', f'weights_file:={weights}']
    ramp_start = plan.shape_start if args.kp_ramp_start == 'lemniscate' else 0.0
    ctrl += ['-p', f'kp_ramp_start_time:={ramp_start:.9f}']
    if args.no_learning:
        ctrl += ['-p', 'learning_enabled:=false']
    ctrl += cond_ctrl
    end = START + plan.duration + TAIL
    sim = [arg for path in [config_file('sim.yaml')] + robot_files
           for arg in ('--params-file', path)] + ['-p', f'mode:={args.mode}', *cond_sim]
    if args.mode == 'lockstep':
        sim += lockstep_sim_args(end)
        ctrl += [a for name in ('joint_state_timeout', 'pose_timeout')
                 for a in ('-p', f'{name}:={LOCKSTEP_WATCHDOG!r}')]
    tapped, merge = [], []
    if tap:  # the per-step topics recorded in-process, merged by the recorder at its stop
        ctrl += ['-p', f'record_tap:={taps["controller"]}']
        sim += ['-p', f'record_tap:={taps["sim"]}']
        tapped = tapped_topics()
        merge = ['--tapped', *tapped, '--merge', taps['controller'], taps['sim']]
    return dict(
        name=variant, run_dir=run_dir, log_dir=os.path.join(run_dir, 'logs'), mcap=mcap,
        plan=plan, start=START, end=end, lap_start=lap_start,
        controller_ros_args=ctrl, sim_ros_args=sim,
        sim_events=events,
        topics=contract_topics(num_modules),
        recorder_args=['--output', mcap, '--topics', *contract_topics(num_modules),
                       '--metadata', *[f'{k}={v}' for k, v in meta.items()], *merge],
        tapped=tapped, tap_files=list(taps.values()),
        timeout=30.0, startup_timeout=60.0,
        # realtime: the simulator's clock runs from its start, so it may start only once the
        # controller holds the plan (a long plan takes seconds to convert; lockstep waits anyway)
        wait_for_plan=args.mode == 'realtime',
        sim_prefix=netns_prefix(getattr(args, 'sim_netns', None)))


def lockstep_sim_args(end):
    """
    Return the simulator arguments of a deterministic lockstep run ending at ``end`` (s).

    Start when the controller and the recorder are matched (no start-up race),
    stop advancing at ``end`` (a fixed number of steps, however late the stop
    comes), and wall-clock timeouts long enough never to fire on a loaded
    machine (each firing would insert a step out of turn; the session itself
    stops a run stalled for 30 s).
    """
    return ['-p', 'lockstep_start_subscribers:=2',
            '-p', f'lockstep_timeout:={LOCKSTEP_WATCHDOG!r}',
            '-p', f'lockstep_end_time:={float(end)!r}']


def netns_prefix(netns):
    """Return the command prefix that runs a child in network namespace ``netns`` (or none)."""
    return ['ip', 'netns', 'exec', netns] if netns else []


def run_variant(args, variant, weights, plan, num_modules, log):
    """Run, record and report one variant; return its summary row dict."""
    from dlc_ros.report.cli import run_report
    from dlc_ros.tools.experiment_session import run_session
    spec = session_spec(args, variant, weights, plan, num_modules)
    log(f'{variant}: starting sim ({args.mode}), controller and recorder; '
        f'{spec["end"]:.1f} s of simulated time (logs in {spec["log_dir"]})')
    session = run_session(spec, log)
    log(f'{variant}: done in {session["wall"]:.1f} s wall; writing the report ...')
    report = run_report(spec['mcap'], spec['run_dir'])
    row = summ.row(variant, report, spec, session)
    with open(os.path.join(spec['run_dir'], 'summary.json'), 'w', encoding='utf-8') as f:
        json.dump(row, f, indent=2)
    return row


def build_parser():
    """Return the command-line parser of ``experiment``."""
    p = argparse.ArgumentParser(
        prog='experiment',
        description='Run the paper experiment in simulation: pre-train near home, then sim, '
                    'controller and recorder over ROS 2, lemniscate laps, report.')
    p.add_argument('--variant', choices=('region', 'tracking', 'both'), default='both')
    p.add_argument('--laps', type=int, default=3, help='lemniscate laps (default 3)')
    p.add_argument('--period', type=float, default=shapes.PAPER_PERIOD,
                   help='lap period T, s (default 20)')
    p.add_argument('--out', help='run folder (default: a new runs/<UTC time>, with '
                   'runs/latest linking to it; old runs are kept)')
    p.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep',
                   help='simulator mode (default lockstep: faster than real time)')
    p.add_argument('--weights', help='pre-trained weights file (default: DIR/pretrained.npz, '
                   'made on first use)')
    p.add_argument('--no-learning', action='store_true',
                   help='freeze the pre-trained weights (baseline)')
    p.add_argument('--condition', choices=conditions.NAMES, default='ideal',
                   help='sensing condition (dlc_ros.bench.conditions, docs/sensing.md): '
                        'ideal (default), camera, tool, camera+tool')
    p.add_argument('--sim-netns', metavar='NS',
                   help='run the simulator in network namespace NS (ip netns exec; needs root): '
                        'the two-host set-up of scripts/two_hosts.sh')
    p.add_argument('--config', metavar='YAML', help='extra controller params file applied '
                   'after config/experiment_<variant>.yaml')
    p.add_argument('--kp-ramp-start', choices=('plan', 'lemniscate'), default='lemniscate',
                   help='k_p ramp clock: lemniscate (starts with the first lap, the paper\'s '
                        't/T; default) or plan (starts with the trajectory at home)')
    p.add_argument('--robot', choices=robots.ROBOTS, default=robots.DEFAULT_ROBOT,
                   help='robot description (default ur5e, the paper\'s arm)')
    p.add_argument('--recording', choices=('tap', 'dds'), default='tap',
                   help='tap (default): controller and simulator record their per-step '
                        'topics in-process and the recorder merges them; dds: the recorder '
                        'subscribes every topic')
    return p


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _interrupt(signum, frame):
    # a second signal must not cut the children's shutdown short: ignore it from now on
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    raise KeyboardInterrupt(signal.Signals(signum).name)


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros experiment``."""
    args, _ = parse(build_parser(), argv)
    if args.laps < 1 or not args.period > 0.0:
        print('experiment: need --laps >= 1 and --period > 0', file=sys.stderr)
        return 2
    if args.out is None:
        args.out = new_run_dir('runs')
    os.makedirs(args.out, exist_ok=True)

    def log(text):
        print(text, flush=True)

    # SIGTERM and SIGHUP end the run like Ctrl-C: the sessions' finally blocks stop the
    # children (zero command, recorder file closed); by default they would be orphaned
    for sig in STOP_SIGNALS:
        signal.signal(sig, _interrupt)
    t0 = time.monotonic()
    variants = ('region', 'tracking') if args.variant == 'both' else (args.variant,)
    rows = []
    try:
        weights = ensure_weights(args, log)
        num_modules = len(read_weights(weights)[0]['hidden_sizes']) - 1
        plan = make_plan(args.period, args.laps, args.robot)
        with ros_domain():
            for variant in variants:
                rows.append(run_variant(args, variant, weights, plan, num_modules, log))
    except (ChildError, WeightsFileError, ResourceError, OSError, ValueError) as exc:
        print(f'experiment: error: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        print(f'experiment: interrupted{f" ({exc})" if str(exc) else ""}; children stopped',
              file=sys.stderr)
        return 130
    wall = time.monotonic() - t0
    summ.write(args.out, rows, wall, vars(args))
    print(summ.table(rows))
    print(f'experiment: wall time {wall:.1f} s; results in {os.path.abspath(args.out)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
