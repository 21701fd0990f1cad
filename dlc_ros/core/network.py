r"""
Per-column deep network estimating the Jacobian (eq000, eq0000, eq0, eq2).

Column k of the Jacobian, j_k(q) (p,), is estimated by its own network

.. math::

    z_{0k} = q,\quad u_{lk} = \hat W_{lk} z_{l-1,k},\quad
    z_{lk} = \sigma(u_{lk})\ (l = 1..n-1),\quad
    \hat j_k = \hat W_{nk} z_{n-1,k}

and :math:`\hat J = [\hat j_1 \dots \hat j_m]` (eq0).  The m networks
are stacked so one batched matmul evaluates every column:

- ``W[l-1]``, l = 1..n-1: shape (m, h_l, h_{l-1}) with h_0 = m (input q);
- ``W[n-1]`` (= W_n, tracking-error output layer): shape (m, p, h_{n-1});
- ``Wo[l-1]``, l = 1..n-2: output heads of the estimated-error modules
  (eq1), shape (m, p, h_l).

No biases: the paper's networks (eq000) have none.  hidden_sizes
(h_1..h_{n-1}) of length L gives n = L + 1 layers and n - 2 = L - 1
estimated-error modules (paper: (24, 24, 24), n = 4, modules l = 1, 2).
"""

import numpy as np

from dlc_ros.core.activations import get_activation


#: The config settings that fix a network's shape and initial weights (read-only at run time).
STRUCTURAL_SETTINGS = ('hidden_sizes', 'activation', 'init_seed', 'init_scale')


def network_from_config(config, num_joints, task_dim):
    """Return the seeded ColumnNetworks of ``config`` (hidden_sizes, activation, init_*)."""
    return ColumnNetworks(num_joints, task_dim, config.hidden_sizes, config.activation,
                          config.init_seed, config.init_scale)


class ForwardCache:
    """
    Forward pass of all columns at one q.

    Attributes: ``z`` list of n arrays, z[0] = q (m,), z[l] (m, h_l);
    ``u`` list of pre-activations, u[l] (m, h_l) for l = 1..n-1 (u[0] None);
    ``dz`` derivatives sigma'(u_l), dz[l] (m, h_l) (dz[0] None);
    ``columns`` (m, p) = rows j_k^T, so the Jacobian is ``columns.T``.
    """

    __slots__ = ('z', 'u', 'dz', 'columns')

    def __init__(self, z, u, dz, columns):
        self.z = z
        self.u = u
        self.dz = dz
        self.columns = columns

    @property
    def jacobian(self):
        """Return the estimated Jacobian (p, m) (eq0)."""
        return self.columns.T


class ColumnNetworks:
    """m stacked column networks with estimated-error module heads."""

    def __init__(self, num_joints, task_dim, hidden_sizes=(24, 24, 24),
                 activation='sigmoid', seed=0, init_scale=1.0):
        """
        Create randomly initialised weights (seeded, reproducible).

        Weights are drawn from N(0, (init_scale / sqrt(fan_in))^2).
        """
        self.num_joints = int(num_joints)
        self.task_dim = int(task_dim)
        self.hidden_sizes = tuple(int(h) for h in hidden_sizes)
        if self.num_joints < 1 or self.task_dim < 1 or not self.hidden_sizes:
            raise ValueError('need num_joints >= 1, task_dim >= 1 and at least '
                             'one hidden layer')
        self.activation = activation
        self.sigma, self.dsigma = get_activation(activation)
        rng = np.random.default_rng(seed)
        m, p = self.num_joints, self.task_dim
        sizes = (m,) + self.hidden_sizes
        self.W = [rng.normal(0.0, init_scale / np.sqrt(sizes[i]),
                             (m, sizes[i + 1], sizes[i]))
                  for i in range(len(self.hidden_sizes))]
        self.W.append(rng.normal(0.0, init_scale / np.sqrt(sizes[-1]),
                                 (m, p, sizes[-1])))
        self.Wo = [rng.normal(0.0, init_scale / np.sqrt(h), (m, p, h))
                   for h in self.hidden_sizes[:-1]]
        self._names = tuple([f'W{i + 1}' for i in range(len(self.W))]
                            + [f'Wo{i + 1}' for i in range(len(self.Wo))])

    @property
    def num_layers(self):
        """Return n, the number of weight layers of each column network."""
        return len(self.W)

    @property
    def num_modules(self):
        """Return n - 2, the number of estimated-error modules."""
        return len(self.Wo)

    def layer_names(self):
        """Return names of the weight arrays: W1..Wn then Wo1..Wo(n-2)."""
        return list(self._names)

    def arrays(self):
        """Return the weight arrays in :meth:`layer_names` order (no copy)."""
        return self.W + self.Wo

    def expected_shapes(self):
        """Return {name: shape} of every weight array."""
        return {name: a.shape for name, a in zip(self._names, self.arrays())}

    def get_weights(self):
        """Return a dict name -> copy of each weight array."""
        return {name: a.copy() for name, a in zip(self._names, self.arrays())}

    def set_weights(self, weights):
        """
        Replace all weights from a dict name -> array (copied).

        Raises ValueError naming the array when a name is missing or a shape
        differs from this network's.
        """
        shapes = self.expected_shapes()
        new = {}
        for name, shape in shapes.items():
            if name not in weights:
                raise ValueError(f'weights: missing array {name!r}')
            a = np.array(weights[name], dtype=float)
            if a.shape != shape:
                raise ValueError(f'weights: {name} has shape {a.shape}, expected {shape}')
            new[name] = a
        n = len(self.W)
        self.W = [new[f'W{i + 1}'] for i in range(n)]
        self.Wo = [new[f'Wo{i + 1}'] for i in range(n - 2)]

    def weight_norms(self):
        """Return Frobenius norms (over all columns) in layer_names order."""
        return np.sqrt(np.array([np.vdot(a, a) for a in self.arrays()]))

    def forward(self, q):
        """Evaluate every column at joint angles q (m,); return a ForwardCache."""
        q = np.asarray(q, dtype=float)
        sigma, dsigma = self.sigma, self.dsigma
        z, u, dz = [q], [None], [None]
        u_l = self.W[0] @ q                       # (m, h1)
        for W in self.W[1:]:
            z_l = sigma(u_l)
            u.append(u_l)
            z.append(z_l)
            dz.append(dsigma(z_l))
            u_l = (W @ z_l[:, :, None])[:, :, 0]
        return ForwardCache(z, u, dz, u_l)        # last u_l is j_k, (m, p)

    def jacobian(self, q):
        """Return the estimated Jacobian J(q) (p, m) (eq0000)."""
        return self.forward(q).jacobian

    def module_velocities(self, cache, qdot):
        """Return sum_k Wo_lk Phi_lk (n-2, p) for each module (eq1, network term)."""
        qdot = np.asarray(qdot, dtype=float)
        out = np.empty((len(self.Wo), self.task_dim))
        for i, Wo in enumerate(self.Wo):
            out[i] = qdot @ (Wo @ cache.z[i + 1][:, :, None])[:, :, 0]
        return out
