"""Galla's mean-field equations (geometric dances), as ``kilobee mean-field``.

    from kilobee import mean_field
    mean_field.stationary([7, 10], [0.3, 0.3], 0.6)["f"]
    mean_field.crossover([7, 10], [0.3, 0.3])["lambda_star"]
    mean_field.integrate([7, 10], [0.3, 0.3], 0.6, t_end=100)   # (times, k + 1) array
"""

from . import _kilobee


def stationary(quality, discovery, lambda_):
    """The physical, linearly stable stationary point.

    Parameters
    ----------
    quality : sequence of float
        The sites' qualities q_j (mean dance durations), each > 0.
    discovery : sequence of float
        The sites' discovery probabilities pi_j, one per site.
    lambda_ : float
        The interdependence lambda in [0, 1].

    Returns
    -------
    dict
        ``f`` (f_0..f_k), ``consensus`` (Q for the best site), ``stable``
        and ``eigenvalues`` (of the Jacobian), the same values as
        ``kilobee mean-field stationary --format json``.

    Raises
    ------
    ValueError
        A value out of range, or ``discovery`` not one per site.
    """
    f, consensus, stable, eigenvalues = _kilobee.stationary(list(quality), list(discovery), float(lambda_))
    return {"f": f, "consensus": consensus, "stable": stable, "eigenvalues": eigenvalues}


def crossover(quality, discovery):
    """The consensus crossover lambda*: where the stationary Q changes sign.

    Parameters
    ----------
    quality : sequence of float
        The sites' qualities q_j, each > 0.
    discovery : sequence of float
        The sites' discovery probabilities pi_j, one per site.

    Returns
    -------
    dict
        ``{"lambda_star": float or None, "regime": str}``, as
        ``kilobee mean-field crossover --format json``.

    Raises
    ------
    ValueError
        A value out of range, or ``discovery`` not one per site.
    """
    lambda_star, regime = _kilobee.crossover(list(quality), list(discovery))
    return {"lambda_star": lambda_star, "regime": regime}


def integrate(quality, discovery, lambda_, initial=None, times=None, t_end=300.0, dt=1.0, rtol=1e-10):
    """f_0..f_k over time, integrated with Dormand–Prince 5(4).

    Parameters
    ----------
    quality : sequence of float
        The sites' qualities q_j, each > 0.
    discovery : sequence of float
        The sites' discovery probabilities pi_j, one per site.
    lambda_ : float
        The interdependence lambda in [0, 1].
    initial : sequence of float, optional
        f_0..f_k at the first time (default: all uncommitted).
    times : sequence of float, optional
        Increasing output times (default: ``0, dt, .., t_end``).
    t_end : float, default 300
        The last output time when ``times`` is not given.
    dt : float, default 1
        The spacing of output times when ``times`` is not given.
    rtol : float, default 1e-10
        Relative tolerance in (0, 1) (the absolute one is 1% of it).

    Returns
    -------
    numpy.ndarray
        Shape ``(len(times), k + 1)``: f_0..f_k at each time.

    Raises
    ------
    ValueError
        A value out of range, ``discovery`` not one per site, or ``rtol``
        outside (0, 1).
    """
    k = len(quality)
    if initial is None:
        initial = [1.0] + [0.0] * k
    if times is None:
        steps = int(t_end / dt + 1e-9)
        times = [i * dt for i in range(steps + 1)]
    return _kilobee.integrate(list(quality), list(discovery), float(lambda_), [float(x) for x in initial],
                              [float(t) for t in times], rtol)
