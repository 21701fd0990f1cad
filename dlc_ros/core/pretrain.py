r"""
Offline pre-training of the column networks (Section 4).

Minimises the mean squared velocity error over a dataset of S samples

.. math::

    L(W) = \frac{1}{S}\sum_s \|\dot x_s - \hat J(q_s; W)\,\dot q_s\|^2

with analytic gradients through every layer W_1..W_n of every column and
Adam (Kingma & Ba) written in numpy; full batch or seeded mini-batches, so
a seed reproduces the result exactly.  The module heads Wo_l are then
fitted by ridge least squares with the hidden layers fixed
(sum_k Wo_lk Phi_lk ~ xdot is linear in Wo_l), so the observers of eq1
start consistent with the tracking layers.
"""

from collections import namedtuple

import numpy as np

#: losses: per-epoch training loss (m^2/s^2); head_losses: per-module loss after the fit.
PretrainResult = namedtuple('PretrainResult', 'losses initial_loss final_loss head_losses')


def _forward_batch(net, q):
    """Return (z list, columns (S, m, p)) for a batch q (S, m); z[0] = q, z[l] (S, m, h_l)."""
    z = [q]
    a = np.einsum('khj,sj->skh', net.W[0], q)
    for W in net.W[1:]:
        z_l = net.sigma(a)
        z.append(z_l)
        a = (W @ z_l[..., None])[..., 0]
    return z, a


def loss(net, dataset):
    """Return the mean of ||xdot - J_hat(q) qdot||^2 over the dataset."""
    _, cols = _forward_batch(net, dataset.q)
    r = np.einsum('skp,sk->sp', cols, dataset.qdot) - dataset.xdot
    return float(np.mean(np.sum(r * r, axis=1)))


def loss_and_gradients(net, q, qdot, xdot):
    """Return (loss, [dL/dW_1 .. dL/dW_n]) for a batch (analytic backpropagation)."""
    S = len(q)
    z, cols = _forward_batch(net, q)
    r = np.einsum('skp,sk->sp', cols, qdot) - xdot
    value = float(np.mean(np.sum(r * r, axis=1)))
    g_out = (2.0 / S) * r[:, None, :] * qdot[:, :, None]          # dL/dj_k, (S, m, p)
    n = len(net.W)
    grads = [None] * n
    grads[n - 1] = np.einsum('skp,skh->kph', g_out, z[n - 1])
    back = np.einsum('kph,skp->skh', net.W[n - 1], g_out)          # dL/dz_{n-1}
    for i in range(n - 2, -1, -1):                                  # weight array W[i]
        delta = back * net.dsigma(z[i + 1])
        if i == 0:
            grads[0] = np.einsum('skh,sj->khj', delta, z[0])
        else:
            grads[i] = np.einsum('skh,skj->khj', delta, z[i])
            back = np.einsum('khj,skh->skj', net.W[i], delta)
    return value, grads


def fit_module_heads(net, dataset, ridge=1e-6):
    """
    Fit every module head Wo_l by ridge least squares; return the per-module loss.

    Features: z_lk (q_s) qdot_sk for all k, j, so xdot_s ~ Wo_l features (eq1).
    """
    z, _ = _forward_batch(net, dataset.q)
    S, m = dataset.q.shape
    p = dataset.xdot.shape[1]
    losses = []
    for i in range(len(net.Wo)):
        h = z[i + 1].shape[2]
        F = (z[i + 1] * dataset.qdot[:, :, None]).reshape(S, m * h)
        A = F.T @ F + ridge * S * np.eye(m * h)
        coef = np.linalg.solve(A, F.T @ dataset.xdot)              # (m h, p)
        net.Wo[i] = coef.reshape(m, h, p).transpose(0, 2, 1).copy()
        r = F @ coef - dataset.xdot
        losses.append(float(np.mean(np.sum(r * r, axis=1))))
    return losses


def pretrain(net, dataset, epochs=500, learning_rate=3e-3, batch_size=None, seed=0,
             callback=None, fit_heads=True, head_ridge=1e-6):
    """
    Fit ``net`` (ColumnNetworks, modified in place) to a Dataset; return a PretrainResult.

    Adam with the given learning rate; batch_size None means full batch;
    callback(epoch, loss) is called after every epoch (progress reporting).
    Reproducible: the same seed, data and start weights give the same result.
    """
    rng = np.random.default_rng(seed)
    S = len(dataset.q)
    bs = S if batch_size is None else max(1, min(int(batch_size), S))
    m1 = [np.zeros_like(w) for w in net.W]
    m2 = [np.zeros_like(w) for w in net.W]
    b1, b2, eps = 0.9, 0.999, 1e-8
    initial = loss(net, dataset)
    losses = []
    step = 0
    for epoch in range(int(epochs)):
        order = rng.permutation(S) if bs < S else np.arange(S)
        total = 0.0
        for start in range(0, S, bs):
            idx = order[start:start + bs]
            value, grads = loss_and_gradients(net, dataset.q[idx], dataset.qdot[idx],
                                              dataset.xdot[idx])
            total += value * len(idx)
            step += 1
            for i, g in enumerate(grads):
                m1[i] = b1 * m1[i] + (1 - b1) * g
                m2[i] = b2 * m2[i] + (1 - b2) * g * g
                mh = m1[i] / (1 - b1 ** step)
                vh = m2[i] / (1 - b2 ** step)
                net.W[i] = net.W[i] - learning_rate * mh / (np.sqrt(vh) + eps)
        losses.append(total / S)
        if callback is not None:
            callback(epoch, losses[-1])
    head_losses = fit_module_heads(net, dataset, head_ridge) if fit_heads else []
    return PretrainResult(losses, initial, loss(net, dataset), head_losses)
