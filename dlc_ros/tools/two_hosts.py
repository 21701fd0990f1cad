"""
Two network hosts on one machine: Linux network namespaces joined by a veth pair.

::

    python -m dlc_ros.tools.two_hosts [--name dlc] [--static-peers] [--keep]
        experiment [experiment args ...]        # run the experiment across the link
    python -m dlc_ros.tools.two_hosts up | down  # only create / remove the hosts

(``scripts/two_hosts.sh`` is the same.)  Needs root (``ip netns``, ``ip
link``).  Host ``<name>_sim`` (address 10.217.0.1/24 on veth ``<name>s``)
runs the simulator, host ``<name>_ctl`` (10.217.0.2/24 on ``<name>c``) the
controller, the recorder and the experiment's own node.  Nothing else is on
the link: the addresses are a private test subnet that exists only on this
veth pair.

Discovery is set as for two machines: ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``
(multicast on the veth; a 224.0.0.0/4 route is added on it, the namespaces
have no default route), or with ``--static-peers`` ``ROS_STATIC_PEERS`` = the
hosts' addresses (unicast discovery; one list for both, as the experiment
hands its environment to the simulator), and the caller's ``ROS_DOMAIN_ID``
(a free one is reserved when unset).  Fast DDS gets
config/fastdds_udpv4_only.xml (``FASTRTPS_DEFAULT_PROFILES_FILE``): UDPv4
only, no shared memory, so every byte between the hosts crosses the veth
(the byte counters of the link are printed).  The hosts are removed on exit,
also after an error or Ctrl-C (``--keep`` leaves them for inspection).
"""

import argparse
import atexit
import json
import os
import signal
import subprocess
import sys

from dlc_ros.resources import config_file

SUBNET = '10.217.0'  # private test subnet, only on the veth pair
PROFILE = 'fastdds_udpv4_only.xml'
SIM, CTL = 'sim', 'ctl'


class NetnsError(RuntimeError):
    """The namespaces or the link could not be set up (message says why)."""


def _ip(*args, check=True):
    try:
        proc = subprocess.run(['ip', *args], capture_output=True, text=True, timeout=10.0)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise NetnsError(f'ip {" ".join(args)}: {exc}') from exc
    if check and proc.returncode != 0:
        raise NetnsError(f'ip {" ".join(args)} failed: {proc.stderr.strip() or proc.returncode}')
    return proc.stdout


class TwoHosts:
    """Two namespaces ``<name>_sim`` and ``<name>_ctl`` and the veth pair between them."""

    def __init__(self, name='dlc', static_peers=False):
        if not name.isidentifier() or len(name) > 12:
            raise ValueError(f'host name prefix {name!r}: an identifier of at most 12 chars')
        self.name = name
        self.static_peers = static_peers
        self.ns = {SIM: f'{name}_sim', CTL: f'{name}_ctl'}
        self.dev = {SIM: f'{name}s', CTL: f'{name}c'}  # interface names <= 15 chars
        self.addr = {SIM: f'{SUBNET}.1', CTL: f'{SUBNET}.2'}
        self.created = False

    # -------------------------------------------------------------- set-up
    def up(self):
        """Create both namespaces and the link; raise NetnsError (after cleaning up)."""
        self.down()  # left over from a killed run
        try:
            for host in (SIM, CTL):
                _ip('netns', 'add', self.ns[host])
            self.created = True
            _ip('link', 'add', self.dev[SIM], 'type', 'veth', 'peer', 'name', self.dev[CTL])
            for host in (SIM, CTL):
                ns, dev = self.ns[host], self.dev[host]
                _ip('link', 'set', dev, 'netns', ns)
                _ip('-n', ns, 'addr', 'add', f'{self.addr[host]}/24', 'dev', dev)
                _ip('-n', ns, 'link', 'set', 'lo', 'up')
                _ip('-n', ns, 'link', 'set', dev, 'up')
                _ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', dev)
        except NetnsError:
            self.down()
            raise
        return self

    def down(self):
        """Remove both namespaces (the veth pair goes with them); never raises."""
        for host in (SIM, CTL):
            _ip('netns', 'del', self.ns[host], check=False)
        _ip('link', 'del', self.dev[SIM], check=False)  # if it never moved into a namespace
        self.created = False

    def __enter__(self):
        return self.up()

    def __exit__(self, *exc):
        self.down()

    # ------------------------------------------------------------ the link
    def set_link(self, up, host=CTL):
        """Bring the link down or up at ``host``'s end (the other end sees no carrier)."""
        _ip('-n', self.ns[host], 'link', 'set', 'dev', self.dev[host], 'up' if up else 'down')
        if up:  # the route goes with the link
            _ip('-n', self.ns[host], 'route', 'replace', '224.0.0.0/4', 'dev', self.dev[host])

    def set_mtu(self, mtu):
        """Set the MTU of both ends of the link."""
        for host in (SIM, CTL):
            _ip('-n', self.ns[host], 'link', 'set', 'dev', self.dev[host], 'mtu', str(int(mtu)))

    def counters(self, host=CTL):
        """Return {'rx_bytes', 'tx_bytes', 'rx_packets', 'tx_packets'} of ``host``'s end."""
        out = json.loads(_ip('-n', self.ns[host], '-j', '-s', 'link', 'show', 'dev',
                             self.dev[host]))
        stats = out[0]['stats64']
        return {'rx_bytes': stats['rx']['bytes'], 'tx_bytes': stats['tx']['bytes'],
                'rx_packets': stats['rx']['packets'], 'tx_packets': stats['tx']['packets']}

    # ---------------------------------------------------------- processes
    def prefix(self, host):
        """Return the command prefix that runs a program on ``host``."""
        return ['ip', 'netns', 'exec', self.ns[host]]

    def env(self, host, base=None):
        """Return the environment of a ROS process on ``host`` (discovery as for two machines)."""
        env = dict(os.environ if base is None else base)
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
        if self.static_peers:  # both hosts' addresses: the experiment passes its env on
            env['ROS_STATIC_PEERS'] = ';'.join(self.addr[h] for h in (SIM, CTL))
        else:
            env.pop('ROS_STATIC_PEERS', None)
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = config_file(PROFILE)
        return env


def available(name='dlcprobe'):
    """Return None when namespaces and a veth pair can be created here, else the reason."""
    if os.geteuid() != 0:
        return 'network namespaces need root (ip netns add); not root here'
    try:
        with TwoHosts(name):
            pass
    except NetnsError as exc:
        return f'cannot create network namespaces / veth: {exc}'
    return None


def run_experiment(hosts, experiment_args):
    """Run ``experiment`` on the controller host, its simulator on the sim host; return rc."""
    from dlc_ros.ros.domain import ros_domain
    with ros_domain() as did:
        env = hosts.env(CTL)
        env['ROS_DOMAIN_ID'] = str(did)
        cmd = [*hosts.prefix(CTL), sys.executable, '-m', 'dlc_ros.tools.experiment',
               '--sim-netns', hosts.ns[SIM], *experiment_args]
        print(f'two_hosts: ROS_DOMAIN_ID={did}, discovery '
              f'{"ROS_STATIC_PEERS" if hosts.static_peers else "SUBNET multicast"}, '
              f'profile {env["FASTRTPS_DEFAULT_PROFILES_FILE"]}\n$ {" ".join(cmd)}', flush=True)
        before = hosts.counters(CTL)
        rc = subprocess.call(cmd, env=env)
        after = hosts.counters(CTL)
    print('two_hosts: bytes over the link (controller host): received '
          f'{after["rx_bytes"] - before["rx_bytes"]}, sent '
          f'{after["tx_bytes"] - before["tx_bytes"]}', flush=True)
    return rc


def main(argv=None):
    """Entry point of scripts/two_hosts.sh."""
    p = argparse.ArgumentParser(prog='two_hosts', description=__doc__.split('\n\n')[0])
    p.add_argument('--name', default='dlc', help='namespace prefix (default dlc)')
    p.add_argument('--static-peers', action='store_true',
                   help='unicast discovery (ROS_STATIC_PEERS) instead of SUBNET multicast')
    p.add_argument('--keep', action='store_true', help='leave the hosts in place at the end')
    p.add_argument('action', choices=('up', 'down', 'experiment'))
    p.add_argument('rest', nargs=argparse.REMAINDER, help='experiment arguments')
    args = p.parse_args(argv)
    hosts = TwoHosts(args.name, args.static_peers)
    if args.action == 'down':
        hosts.down()
        return 0
    try:
        hosts.up()
    except NetnsError as exc:
        print(f'two_hosts: error: {exc}', file=sys.stderr)
        return 1
    print(f'two_hosts: {hosts.ns[SIM]} ({hosts.addr[SIM]}) <-> {hosts.ns[CTL]} '
          f'({hosts.addr[CTL]}) over veth {hosts.dev[SIM]}/{hosts.dev[CTL]}', flush=True)
    if args.action == 'up':
        return 0
    if not args.keep:
        atexit.register(hosts.down)
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    try:
        return run_experiment(hosts, args.rest)
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
