"""
Activation functions sigma of the column networks and their derivatives.

The paper (Section 4) uses the logistic sigmoid in every hidden layer; tanh is
offered as an alternative.  The derivative is expressed through the output
z = sigma(u), which the forward pass already holds, so Phi' (the diagonal
matrix defined after eq10) costs one multiply per unit.
"""

import numpy as np

#: Names accepted by :func:`get_activation`.
ACTIVATIONS = ('sigmoid', 'tanh')


def sigmoid(u):
    """Return the logistic function 1 / (1 + exp(-u)), elementwise (any shape)."""
    # Same value written through tanh: one ufunc, and no overflow for large |u|.
    z = np.multiply(u, 0.5)
    np.tanh(z, out=z)
    z *= 0.5
    z += 0.5
    return z


def sigmoid_grad_from_output(z):
    """Return d sigmoid / du = z (1 - z) given z = sigmoid(u)."""
    d = 1.0 - z
    d *= z
    return d


def tanh(u):
    """Return the hyperbolic tangent of u, elementwise (any shape)."""
    return np.tanh(u)


def tanh_grad_from_output(z):
    """Return d tanh / du = 1 - z^2 given z = tanh(u)."""
    return 1.0 - z * z


def get_activation(name):
    """
    Return ``(sigma, dsigma_from_output)`` for an activation name.

    Raises ValueError naming the allowed choices for an unknown name.
    """
    if name == 'sigmoid':
        return sigmoid, sigmoid_grad_from_output
    if name == 'tanh':
        return tanh, tanh_grad_from_output
    raise ValueError(
        f'unknown activation {name!r}; allowed: {", ".join(ACTIVATIONS)}')
