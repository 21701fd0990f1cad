"""
Weights file of the deep-Jacobian network (.npz, versioned).

Format (numpy ``.npz``, no pickled objects):

- ``format``: the string ``dlc_ros.deep_jacobian_weights``;
- ``version``: integer, currently 1;
- ``num_joints`` m, ``task_dim`` p, ``hidden_sizes`` (n-1,) int,
  ``activation`` string;
- ``W1``..``Wn`` (m, h_l, h_{l-1}) and (m, p, h_{n-1}); ``Wo1``..``Wo{n-2}``
  (m, p, h_l), as in dlc_ros.core.network;
- ``metadata``: JSON text (free-form: how the weights were made).

A file of another format, version, structure or shape, or with non-finite
values, is refused with a WeightsFileError naming the file and the mismatch.
"""

import json
import os

import numpy as np

FORMAT = 'dlc_ros.deep_jacobian_weights'
VERSION = 1


class WeightsFileError(ValueError):
    """A weights file is unreadable or does not fit the network."""


def save_weights(path, network, metadata=None):
    """Write the network's weights to ``path`` (.npz); return the path written."""
    path = os.fspath(path)
    arrays = network.get_weights()
    tmp = path + '.tmp.npz'
    # Write then rename, so a crash never leaves a half-written weights file.
    np.savez(tmp, format=np.array(FORMAT), version=np.array(VERSION),
             num_joints=np.array(network.num_joints), task_dim=np.array(network.task_dim),
             hidden_sizes=np.array(network.hidden_sizes, dtype=np.int64),
             activation=np.array(network.activation),
             metadata=np.array(json.dumps(metadata or {})), **arrays)
    os.replace(tmp, path)
    return path


def read_weights(path):
    """
    Return (header dict, arrays dict) from a weights file, checking format and version.

    header: num_joints, task_dim, hidden_sizes (tuple), activation, metadata (dict).
    """
    path = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except Exception as exc:  # noqa: B902 - any read failure means the same to the user
        raise WeightsFileError(f'{path}: not a readable .npz weights file ({exc})') from exc
    fmt = str(data.get('format', ''))
    if fmt != FORMAT:
        raise WeightsFileError(f'{path}: format {fmt!r} is not {FORMAT!r}')
    version = int(data['version']) if 'version' in data else None
    if version != VERSION:
        raise WeightsFileError(f'{path}: version {version} is not supported '
                               f'(this build reads version {VERSION})')
    try:
        header = dict(num_joints=int(data['num_joints']), task_dim=int(data['task_dim']),
                      hidden_sizes=tuple(int(h) for h in data['hidden_sizes']),
                      activation=str(data['activation']),
                      metadata=json.loads(str(data.get('metadata', '{}'))))
    except (KeyError, ValueError, TypeError) as exc:
        raise WeightsFileError(f'{path}: missing or bad header field ({exc})') from exc
    arrays = {k: v for k, v in data.items() if k.startswith('W')}
    return header, arrays


def load_weights(path, network):
    """
    Load a weights file into ``network`` after checking it fits; return the metadata.

    The network is unchanged when the file is refused.
    """
    path = os.fspath(path)
    header, arrays = read_weights(path)
    want = dict(num_joints=network.num_joints, task_dim=network.task_dim,
                hidden_sizes=network.hidden_sizes, activation=network.activation)
    for key, value in want.items():
        if header[key] != value:
            raise WeightsFileError(f'{path}: {key} = {header[key]!r} but the controller '
                                   f'has {key} = {value!r}')
    for name, shape in network.expected_shapes().items():
        if name not in arrays:
            raise WeightsFileError(f'{path}: array {name} is missing')
        if arrays[name].shape != shape:
            raise WeightsFileError(f'{path}: array {name} has shape {arrays[name].shape}, '
                                   f'expected {shape}')
        if not np.all(np.isfinite(arrays[name])):
            raise WeightsFileError(f'{path}: array {name} has non-finite values')
    network.set_weights(arrays)
    return header['metadata']
