"""The curve operations the layers below call through :mod:`symspiral.hooks`: the geometry queries of every curve
(:class:`~symspiral.queries.GeometryQueries`) and :class:`~symspiral.core.spline.Spline`'s geometry, design and
associated-curve methods.  Registered when the package is imported (``symspiral/__init__.py`` imports this
module); each imports its module on first call, so importing this loads nothing else."""

from __future__ import annotations

from symspiral.hooks import provide

__all__: list = []


# ------------------------------------------------------------------ the geometry queries (curves/geometry.py)
def _derivative(curve, s, order=1):
    from .geometry import derivative

    return derivative(curve, s, order)


def _project(curve, q, **options):
    from .geometry import project

    return project(curve, q, **options)


def _bounding_box(curve, **options):
    from .geometry import bounding_box

    return bounding_box(curve, **options)


def _intersections(curve, other, **options):
    from .geometry import intersections

    return intersections(curve, other, **options)


def _draw(curve, pen, tol, **options):
    from .outline import draw

    return draw(curve, pen, tol, **options)


def _split(spline, s):
    from .geometry import split

    return split(spline, s)


def _reverse(spline):
    from .geometry import reverse

    return reverse(spline)


def _transformed(spline, matrix):
    from .geometry import transformed

    return transformed(spline, matrix)


# ------------------------------------------------------------------ design (curves/design.py)
def _radius_graph(spline):
    from .design import radius_graph

    return radius_graph(spline)


def _with_radius(spline, i, rho, hold="ends"):
    from .design import with_radius

    return with_radius(spline, i, rho, hold)


def _with_length(spline, i, ds, hold="ends"):
    from .design import with_length

    return with_length(spline, i, ds, hold)


# ------------------------------------------------------------------ associated curves (curves/associated.py)
def _evolute(spline):
    from .associated import evolute

    return evolute(spline)


def _involute(spline, c="eq18"):
    from .associated import involute

    return involute(spline, c)


def _offset(spline, w):
    from .associated import offset

    return offset(spline, w)


for _name, _func in (("derivative", _derivative), ("project", _project), ("bounding_box", _bounding_box),
                     ("intersections", _intersections), ("draw", _draw), ("split", _split), ("reverse", _reverse),
                     ("transformed", _transformed), ("radius_graph", _radius_graph), ("with_radius", _with_radius),
                     ("with_length", _with_length), ("evolute", _evolute), ("involute", _involute),
                     ("offset", _offset)):
    provide(_name, _func)
