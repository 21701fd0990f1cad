"""
The soak tool in short (1 lap realtime at 100 Hz, about 1 min): it samples every node.

The 30-minute soak itself is ``python -m dlc_ros.tools.soak`` (docs/network.md);
this only keeps the tool working: the three nodes found and sampled, the MCAP
size followed, the missed cycles and the per-lap errors read back.
"""

import json
import os

import pytest

from dlc_ros.tools import soak
from dlc_ros.tools.pretrain_cli import build_weights

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_soak_one_lap_samples_every_node(tmp_path, ros_domain):
    weights = str(tmp_path / 'w.npz')
    build_weights(weights, log=lambda text: None)
    out = tmp_path / 'soak'
    rc = soak.main(['--minutes', '0.3', '--rate', '100', '--out', str(out), '--weights', weights,
                    '--sample-period', '2', '--warmup', '10', '--rss-bound', '50',
                    '--drift-ratio', '1.5'])
    with open(os.path.join(out, 'soak.json'), encoding='utf-8') as f:
        result = json.load(f)
    assert rc == 0, result['checks']
    for node in ('sim', 'controller', 'recorder'):
        assert result['checks'][f'rss_{node}']['max_mib'] > 20.0
    sizes = [s['mcap_bytes'] for s in result['samples'] if s['mcap_bytes']]
    assert sizes == sorted(sizes) and sizes[-1] > 100_000
    assert result['missed']['joint_states'] > 2000 and len(result['laps']) == 1
    assert os.path.getsize(out / 'soak.png') > 10_000
