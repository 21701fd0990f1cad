"""
Service handlers of the ``dlc_controller`` node: weights files, reset, pause.

A mixin of :class:`dlc_ros.nodes.controller_node.ControllerNode` (it uses the
node's ``core``, ``p``, ``config``, ``_lock`` and ``_primed``); each handler
returns ``(success, message)`` for the std_srvs response built in
``controller_io``.  A baseline without weights files (or without a
re-initialisation) answers success=False saying so.
"""

from dlc_ros.core.pipeline import REINITIALISE, WEIGHTS_FILE
from dlc_ros.core.weights_io import WeightsFileError


class WeightsServices:
    """~/save_weights, ~/load_weights, ~/reset_learning and ~/pause."""

    def _unsupported(self, what):
        return False, f'{what} is not supported by controller_type {self.kind!r}'

    def save_weights(self, path=None):
        """Write the weights to ``path`` or ``autosave_path``; return (ok, message)."""
        if WEIGHTS_FILE not in self.core.capabilities:
            return self._unsupported('saving weights')
        path = path or self.p['autosave_path']
        if not path:
            return False, 'autosave_path is empty: nowhere to save'
        try:
            with self._lock:
                self.core.save(path, {'node': self.get_name(), 'joints': self.controlled})
        except OSError as exc:
            return False, f'cannot save weights to {path}: {exc}'
        return True, f'weights saved to {path}'

    def load_weights(self):
        """Load ``weights_file``; return (ok, message). Observers reset next step."""
        if WEIGHTS_FILE not in self.core.capabilities:
            return self._unsupported('loading weights')
        path = self.p['weights_file']
        if not path:
            return False, 'weights_file is empty: nothing to load'
        try:
            with self._lock:
                self.core.load(path)
                self._primed = False
        except (OSError, WeightsFileError) as exc:
            return False, f'cannot load weights: {exc}'
        return True, f'weights loaded from {path}'

    def reset_learning(self):
        """Reload ``weights_file`` or re-initialise randomly; observers reset."""
        if self.p['weights_file'] and WEIGHTS_FILE in self.core.capabilities:
            return self.load_weights()
        if REINITIALISE not in self.core.capabilities:
            return self._unsupported('reset_learning without a weights_file')
        with self._lock:
            self.core.reset_learning()
            self._primed = False
        return True, f'weights re-initialised (seed {self.config.init_seed})'

    def set_paused(self, paused):
        """Pause (zero commands, learning frozen) or resume; return (ok, message)."""
        with self._lock:
            self.paused = bool(paused)
            self.core.learning_enabled = self.learning_flag()
            self._primed = False
        return True, 'paused: zero commands, learning frozen' if paused else 'resumed'
