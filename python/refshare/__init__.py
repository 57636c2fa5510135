"""refshare from Python: reflectance sharing (Zickler et al., EGSR 2005) with numpy in and out.

Every function here calls the Rust library the ``refshare`` command line is built on (no maths is
redone in Python) and releases the GIL while it works. Errors are raised as
:class:`RefshareError` with the message the command line prints after ``error:``.

    import refshare
    cap = refshare.load_capture("tests/data/diligent-ball-mini")
    model = refshare.fit(cap, model="homogeneous", k=5, centres=300)
    img = refshare.render(model, cap, light=[0.3, 0.4, 0.866])   # (h, w, 3) float32
    model.save("ball.rsm")

See docs/python.md for the whole tour, and :mod:`refshare.mitsuba` for the Mitsuba 3 plugin.
"""

from __future__ import annotations

import json
import os
from typing import Callable, Optional, Sequence, Union

import numpy as np

from . import _refshare
from ._refshare import Capture, RefshareError, __version__, kinds
from ._types import EvalReport, FitReport, ImageScore, ProgressEvent, Provenance, SampleCounts

__all__ = [
    "Capture",
    "EvalReport",
    "FitReport",
    "ImageScore",
    "Model",
    "ProgressEvent",
    "Provenance",
    "RefshareError",
    "SampleCounts",
    "Transfer",
    "Views",
    "evaluate",
    "fit",
    "geometry",
    "kinds",
    "load",
    "load_capture",
    "load_model",
    "load_transfer",
    "load_views",
    "photometric_stereo",
    "with_chosen_normals",
    "render",
    "transfer",
    "with_stereo_normals",
    "__version__",
]

Model = _refshare.Model
Transfer = _refshare.Transfer
Views = _refshare.Views


def __dir__() -> list:
    # The API only: not the helpers (json, np, os, typing) this module imports.
    return sorted(__all__)
PathLike = Union[str, os.PathLike]


def load(directory: PathLike) -> Union[Capture, Views]:
    """Read a capture folder of either kind, as the command line does: one view
    (:func:`load_capture`) or many (:func:`load_views`), told apart by its files.

    Parameters
    ----------
    directory : str or os.PathLike
        The capture folder (or its ``capture.json``).

    Returns
    -------
    Capture or Views
        What :func:`fit`, :func:`evaluate`, :func:`render` and :func:`transfer` take (they also
        take the path itself).

    Raises
    ------
    RefshareError
        The folder is not a capture, or a file in it is damaged (the message names it).
    """
    if _refshare.capture_kind(os.fspath(directory)) == "views":
        return load_views(directory)
    return load_capture(directory)


def _loaded(capture: Union[Capture, Views, PathLike]) -> Union[Capture, Views]:
    return capture if isinstance(capture, (Capture, Views)) else load(capture)


def load_capture(directory: PathLike) -> Capture:
    """Read a capture directory (refshare's ``capture.json`` layout or DiLiGenT's).

    Parameters
    ----------
    directory : str or os.PathLike
        The capture folder (or its ``capture.json``).

    Returns
    -------
    Capture
        Its ``images`` (n, h, w, 3), ``lights``, ``mask``, ``normals``, ``positions``,
        ``surface`` and ``camera``, as numpy arrays and tuples built on access.

    Raises
    ------
    RefshareError
        The folder is not a capture, or a file in it is damaged (the message names it).
    """
    return _refshare.load_capture(str(directory))


def load_views(directory: PathLike) -> Views:
    """Read a multi-view capture: a mesh seen from calibrated pinhole views (docs/multiview.md).

    Parameters
    ----------
    directory : str or os.PathLike
        A folder with a version-2 ``capture.json`` (or that file), or a DiLiGenT-MV object folder.

    Returns
    -------
    Views
        Its view ``names``, and ``capture(name)``: one view's images, lights and geometry (cast
        from the mesh) as a :class:`Capture`. :func:`render` and :func:`transfer` take it with
        ``view_of=`` and shadow with the mesh.

    Raises
    ------
    RefshareError
        The folder is not a multi-view capture, or a file in it is damaged (the message names it).
    """
    return _refshare.load_views(os.fspath(directory))


def geometry(normals, mask=None, surface=None, positions=None, view=(0.0, 0.0, 1.0)) -> Capture:
    """A capture without images, to render at.

    Parameters
    ----------
    normals : array_like, (h, w, 3)
        Unit normals per pixel.
    mask : array_like of bool, (h, w), optional
        The object's pixels; default every pixel with a non-zero normal.
    surface : array_like, (h, w, 2), optional
        Surface coordinates in [0, 1]²; default the image plane (x right, y up, row 0 at the
        top).
    positions : array_like, (h, w, 3), optional
        World positions; default the image plane.
    view : sequence of 3 floats
        The direction towards an orthographic camera.

    Returns
    -------
    Capture
    """
    n = np.ascontiguousarray(normals, dtype=np.float32)
    m = np.any(n != 0, axis=-1) if mask is None else np.ascontiguousarray(mask, dtype=bool)
    s = None if surface is None else np.ascontiguousarray(surface, dtype=np.float32)
    p = None if positions is None else np.ascontiguousarray(positions, dtype=np.float32)
    return _refshare.geometry_capture(n, m, s, p, [float(c) for c in view])


def _stereo_images(capture: Capture, images) -> list:
    if isinstance(images, str):
        roles = capture.roles
        if images == "all":
            return list(range(len(roles)))
        if images == "inputs":
            chosen = [i for i, r in enumerate(roles) if r == "input"]
            if not chosen:
                raise RefshareError("images: the capture marks no input images (pass images='all' or a list)")
            return chosen
        raise RefshareError(f"images: {images!r}: expected 'inputs', 'all' or a list of indices")
    return [int(i) for i in images]


def photometric_stereo(capture: Union[Capture, PathLike], images="inputs", method: str = "robust") -> dict:
    """Normals by photometric stereo (docs/method.md §5).

    Parameters
    ----------
    capture : Capture or path
    images : ``"inputs"``, ``"all"`` or list of int
        The photos used: by default the inputs only, so that test images never shape the
        geometry.
    method : ``"robust"`` or ``"least-squares"``
        ``robust`` rejects shadows and highlights per pixel.

    Returns
    -------
    dict
        ``{"normals": (h, w, 3) float32, "albedo": (h, w) float32, "unsolved": int}``: zero
        normals outside the mask and at the ``unsolved`` mask pixels.
    """
    cap = _as_capture(capture)
    normals, albedo, unsolved = _refshare.photometric_stereo_arrays(cap, _stereo_images(cap, images), method)
    return {"normals": normals, "albedo": albedo, "unsolved": unsolved}


def with_stereo_normals(capture: Union[Capture, PathLike], images="inputs", method: str = "robust") -> Capture:
    """The capture with its normals replaced by :func:`photometric_stereo`'s.

    Pixels without a normal leave the mask. ``fit(with_stereo_normals(cap), model="lambertian")``
    is photometric-stereo relighting; any other model fits on the estimated normals the same way.

    Parameters
    ----------
    capture : Capture or path
    images, method
        As :func:`photometric_stereo`.

    Returns
    -------
    Capture
    """
    cap = _as_capture(capture)
    return _refshare.capture_with_stereo_normals(cap, _stereo_images(cap, images), method)


def with_chosen_normals(
    capture: Union[Capture, PathLike],
    images="inputs",
    candidates=("robust", "least-squares"),
    seed: int = 0,
) -> tuple:
    """The capture with the normals that predict left-out photos best (docs/method.md §5,
    "Choosing the normals"), as ``refshare capture new --normals ps`` chooses them.

    Each candidate estimates its normals from some of ``images`` and is scored by how well the
    per-pixel diffuse base fitted under them predicts the others; the best one then estimates
    the normals from all of ``images``.

    Parameters
    ----------
    capture : Capture or path
    images : ``"inputs"``, ``"all"`` or list of int
        The photos that shape and judge the normals (by default the inputs only).
    candidates : sequence of str
        ``"robust"``, ``"least-squares"`` (photometric stereo) or ``"given"`` (the capture's
        normals), each optionally followed by ``" refined"`` (refined by the shared reflectance).
    seed : int
        Seed of the scoring model's fits.

    Returns
    -------
    (Capture, list of str)
        The capture under the chosen normals (with a photometric-stereo candidate, pixels robust
        photometric stereo cannot solve leave the mask), and the report: each candidate's score,
        the chosen one marked.
    """
    cap = _as_capture(capture)
    return _refshare.capture_with_chosen_normals(cap, _stereo_images(cap, images), list(candidates), seed)


def load_model(path: PathLike) -> Model:
    """Read a model file written by ``refshare fit`` or :meth:`Model.save`.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Model
    """
    return _refshare.load_model(str(path))


def _as_capture(capture: Union[Capture, PathLike]) -> Capture:
    if isinstance(capture, Views):
        raise RefshareError(
            f"capture: {capture!r} is a multi-view capture: fit, evaluate, render and transfer take "
            "it; for this, pick one view's Capture with .capture(name)"
        )
    return capture if isinstance(capture, Capture) else load_capture(capture)


def fit(
    capture: Union[Capture, Views, PathLike],
    model: str = "auto",
    inputs: Optional[Sequence[str]] = None,
    *,
    k: Optional[int] = None,
    seed: int = 0,
    cast_shadows: Optional[bool] = None,
    progress: Optional[Callable[[ProgressEvent], None]] = None,
    **settings,
) -> Model:
    """Fit a model to the capture's input images, as ``refshare fit`` does.

    Parameters
    ----------
    capture : Capture, Views or path
        A :class:`Views` is fitted as ``refshare fit`` fits a multi-view capture: the union of
        its input images' samples, the mesh's shadows left out, per texel where a kind is per
        point (docs/multiview.md); no ``k`` or ``cast_shadows``.
    model : str
        ``"auto"`` (cross-validation over the inputs, the default) or any kind of :func:`kinds`.
    inputs : sequence of str, optional
        Image names. Default: ``k`` images with spread-out lights, else the images marked
        ``input``.
    k : int, optional
        How many spread-out lights to take (seeded by ``seed``).
    seed : int
        Seeds the input choice and the fit.
    cast_shadows : bool, optional
        Leave out samples in cast shadow (default: what the kind renders).
    progress : callable, optional
        Called with a :class:`ProgressEvent` per stage (``{"stage": ...}``), greedy round
        (``part``, ``round``, ``centres``, ``weighted_rms``, ``max_abs``) or optimizer
        iteration (``iteration``, ``cost``).
    **settings
        The kind's settings by name (``centres=300``, ``m_w=0.5``, ``albedo="global"``,
        ``lobes=2``...; what ``--set KEY=VALUE`` takes); an unknown one raises, listing the
        kind's.

    Returns
    -------
    Model
        Its ``report`` (a :class:`FitReport`) says what the fit did, its ``provenance`` (a
        :class:`Provenance`) what it was fitted to.

    Raises
    ------
    RefshareError
        Naming the setting (``k``, ``inputs``, ``centres``...) and the problem.
    """
    names = None if inputs is None else [str(n) for n in inputs]
    callback = None if progress is None else (lambda text: progress(json.loads(text)))
    # One view or many: the library's Scene makes every choice (inputs, k, cast shadows, a mesh's
    # settings), as for `refshare fit`.
    return _refshare.fit(
        _loaded(capture), str(model), names, k, int(seed), cast_shadows, json.dumps(settings), callback
    )


def _image_indices(model: Model, capture: Capture, images) -> list:
    """``images=``: ``"all"``, ``"test"`` (refshare's rule, as ``refshare eval``), or names and indices."""
    if isinstance(images, str) and images in ("all", "test"):
        return _refshare.choose_images(model, capture, images)
    given = [images] if isinstance(images, str) else list(images)
    return [_refshare.images_by_name(capture, [n])[0] if isinstance(n, str) else int(n) for n in given]


def _lighting(model, capture, light, point_light, intensity, envmap, rotate, samples, seed, noise):
    given = sum(x is not None for x in (light, point_light, envmap))
    if given > 1:
        raise RefshareError("light: give one of light=, point_light= and envmap=")
    if envmap is not None:
        return (str(envmap), float(rotate), int(samples), int(seed), float(noise))
    rgb = [float(c) for c in np.broadcast_to(np.asarray(intensity, dtype=float), (3,))]
    if light is not None:
        return ("directional", [float(c) for c in light], rgb)
    if point_light is not None:
        return ("point", [float(c) for c in point_light], rgb)
    tests = _refshare.test_images(model, capture)
    if not tests:
        raise RefshareError("light: the capture has no test image to take a light from; pass light=")
    kind, xyz, rgb = capture.lights[tests[0]]
    return (kind, list(xyz), list(rgb))


def render(
    model: Model,
    capture: Union[Capture, Views, PathLike],
    light=None,
    *,
    point_light=None,
    intensity=1.0,
    view=None,
    envmap: Optional[PathLike] = None,
    rotate: float = 0.0,
    samples: int = 1024,
    noise: float = 0.01,
    seed: int = 0,
    shadows: bool = True,
    camera=None,
    view_of: Optional[str] = None,
) -> np.ndarray:
    """Render ``model`` at the capture's (or :func:`geometry`'s) pixels.

    Parameters
    ----------
    model : Model
    capture : Capture, Views or path
        A :class:`Views` (:func:`load_views`) renders its view ``view_of`` with cast shadows
        from the mesh's shadow rays, as ``refshare render --view-of``.
    light : sequence of 3 floats, optional
        Direction towards a directional light. Default (no ``light``, ``point_light`` or
        ``envmap``): the light of the capture's first test image, as ``refshare render``.
    point_light : sequence of 3 floats, optional
        A point light's position.
    intensity : float or sequence of 3 floats
        The light's RGB irradiance or radiant intensity (default 1).
    envmap : path, optional
        An equirectangular EXR to light with instead, sampled as ``refshare render --envmap``:
        until each tile's estimated relative noise is at most ``noise``, at most ``samples``
        per pixel.
    rotate : float
        Degrees the map turns about +y.
    samples : int
        The most samples per pixel (exactly this many when ``noise=0``).
    noise : float
        Relative noise target of the environment render (default 1 %).
    seed : int
        Seeds the environment sampling.
    shadows : bool
        Cast shadows from the capture's height field on its own view for the models fitted
        without them (``False`` turns that off).
    camera : tuple, optional
        ``("orthographic", direction towards it)`` or ``("perspective", its centre)`` (a
        ``Capture.camera`` tuple): the same pixels shaded with the new view direction.
    view : sequence of 3 floats, optional
        Shorthand for an orthographic ``camera`` towards it.
    view_of : str, optional
        With a :class:`Views`: the view to render (default: the first). Its default light is its
        own first test image's.

    Returns
    -------
    numpy.ndarray
        (h, w, 3) float32 linear radiance, 0 outside the mask.
    """
    capture = _loaded(capture)
    if isinstance(capture, Views):
        if camera is not None or view is not None:
            raise RefshareError("camera: a multi-view capture renders its own views; name one with view_of=")
        if not shadows:
            raise RefshareError("shadows: a view of a multi-view capture is always shadowed by its mesh")
        own = capture.capture(view_of if view_of is not None else capture.names[0])
        lighting = _lighting(model, own, light, point_light, intensity, envmap, rotate, samples, seed, noise)
        return _refshare.render_view(model, capture, lighting, view_of)
    if view_of is not None:
        raise RefshareError("view_of: only for a multi-view capture (refshare.load_views)")
    cap = _as_capture(capture)
    lighting = _lighting(model, cap, light, point_light, intensity, envmap, rotate, samples, seed, noise)
    if view is not None and camera is not None:
        raise RefshareError("camera: give camera= or view=, not both")
    if view is not None:
        camera = ("orthographic", view)
    cam = None if camera is None else (str(camera[0]), [float(c) for c in camera[1]])
    return _refshare.render(model, cap, lighting, cam, bool(shadows))


def transfer(
    model: Model,
    capture: Union[Capture, Views, PathLike],
    *,
    order: int = 8,
    directions: int = 4096,
    shadows: bool = True,
    view_of: Optional[str] = None,
) -> Transfer:
    """Precompute ``model``'s SH transfer at the capture's view, as ``refshare transfer``.

    Parameters
    ----------
    model : Model
    capture : Capture, Views or path
        A :class:`Views` gives view ``view_of``'s transfer, visibility from the mesh's shadow
        rays, as ``refshare transfer --view-of``.
    order : int
        SH order L: ``(L+1)²`` coefficients per pixel and channel (at most 16).
    directions : int
        Fibonacci quadrature directions (at least twice the coefficients; about half are one
        model query per pixel).
    shadows : bool
        Cast shadows from the capture's height field for the kinds :func:`render` gives them to
        (with a :class:`Views`: the mesh's visibility).
    view_of : str, optional
        With a :class:`Views`: the view (default: the first).

    Returns
    -------
    Transfer
        ``Transfer.relight(envmap, rotate)`` renders any map or rotation by a dot product per
        pixel; ``Transfer.save(path)`` writes the file ``refshare relight`` reads.
    """
    capture = _loaded(capture)
    if isinstance(capture, Views):
        return _refshare.transfer_view(model, capture, int(order), int(directions), bool(shadows), view_of)
    if view_of is not None:
        raise RefshareError("view_of: only for a multi-view capture (refshare.load_views)")
    return _refshare.transfer(model, _as_capture(capture), int(order), int(directions), bool(shadows))


def load_transfer(path: PathLike) -> Transfer:
    """Read a transfer file written by ``refshare transfer`` or :meth:`Transfer.save`.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Transfer
    """
    return _refshare.load_transfer(os.fspath(path))


def evaluate(model: Model, capture: Union[Capture, Views, PathLike], images="test") -> EvalReport:
    """``refshare eval --json``'s report: relative RMS and PSNR per image and over the set.

    Parameters
    ----------
    model : Model
    capture : Capture, Views or path
        A :class:`Views`: every chosen image predicted at its own view with the mesh's shadows,
        pooled into one report (names are paths such as ``v00/l00.exr``).
    images : ``"test"``, ``"all"``, or a sequence of names and indices
        ``"test"`` (the default, as the CLI): the images marked test, else every image that was
        not one of the model's inputs. With a :class:`Views`, names only.

    Returns
    -------
    EvalReport
    """
    capture = _loaded(capture)
    if isinstance(capture, Views):
        if isinstance(images, str) and images in ("all", "test"):
            choice, names = images, []
        else:
            given = [images] if isinstance(images, str) else list(images)
            if not all(isinstance(n, str) for n in given):
                raise RefshareError("images: a multi-view capture's images are named (v00/l00.exr), not numbered")
            choice, names = "named", given
        report_views: EvalReport = json.loads(_refshare.evaluate_views(model, capture, choice, names))
        return report_views
    cap = _as_capture(capture)
    report: EvalReport = json.loads(_refshare.evaluate(model, cap, _image_indices(model, cap, images)))
    return report
