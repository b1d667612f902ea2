"""What each C3D point is: a marker, a model output, or a quantity stored in point slots.

Vicon Nexus and pyCGM2 store their model outputs as C3D points beside the markers: joint angles
(degrees), forces, moments (N mm), powers and scalars, listed by name in the POINT group's
ANGLES, FORCES, MOMENTS, POWERS, SCALARS and REACTIONS parameters; and virtual points such as
Plug-in Gait's bone origins (PELO, LFEO, LTIO ...), joint centres (LHJC, LKJC_CGM_2.4 ...) and
the centre of mass, or Motion Analysis' virtual points (VRHI hip, VRKN knee and VRAN ankle
centres, VMID, VPEL, VRTO, VRHE, VRHA ..., in full V_R.Knee_JC, V_Mid_ASIS ...). None of them
is a marker: they are never fitted, and only markers are lab positions in metres.
"""

import re

MARKER = "marker"
MODEL = "model"
# POINT parameter -> kind of the points it lists
QUANTITY_PARAMETERS = {"ANGLES": "angle", "FORCES": "force", "MOMENTS": "moment", "POWERS": "power",
                       "SCALARS": "scalar", "REACTIONS": "reaction"}
_BY_NAME = [(re.compile(p, re.IGNORECASE), kind) for p, kind in (
    (r"angles?(_|$)", "angle"), (r"(force|grf)(_|$)", "force"), (r"moment(_|$)", "moment"),
    (r"power(_|$)", "power"))]
# Plug-in Gait bone outputs (origin O, anterior A, lateral L, proximal P), pyCGM2 outputs,
# joint centres and centres of mass.
_MODEL_NAMES = re.compile(
    r"^((PEL|HED|TRX|CSP|THO|SKU|[LR](FE|TI|FO|TO|HU|RA|HN|CL|SK))[OAPL]"
    r"|.*_CGM_?[0-9.]*[OAPL]?"
    r"|[LR]?(HJC|KJC|AJC|SJC|EJC|WJC|FJC|TJC)(_.*)?"
    r"|V(MID|PEL|[LR](HI|KN|AN|TO|HE|HA))|V_.+"
    r"|CENT(RE|ER)OFMASS.*|COM|COMFLOOR)$", re.IGNORECASE)


def _listed(parameters):
    out = {}
    point = parameters.get("POINT", {}) if parameters else {}
    for name, kind in QUANTITY_PARAMETERS.items():
        value = point.get(name)
        values = (value,) if isinstance(value, str) else value if isinstance(value, tuple) else ()
        for label in values:
            if isinstance(label, str) and label.strip():
                out.setdefault(label.strip(), kind)
    return out


def kind_of(label, listed=None):
    """The kind of one point.

    Parameters
    ----------
    label : str
        With or without a ``Subject:`` prefix.
    listed : dict
        {label: kind} from the POINT parameters (see :func:`kinds`); it takes precedence over the
        name.

    Returns
    -------
    str
        'marker', 'model' or a quantity: 'angle', 'force', 'moment', 'power', 'scalar', 'reaction'.
    """
    bare = label.rpartition(":")[2].strip()
    base = bare.split("#")[0]
    if listed:
        for name in (label.strip(), bare, base):
            if name in listed:
                return listed[name]
    if _MODEL_NAMES.match(base):
        return MODEL
    for pattern, kind in _BY_NAME:
        if pattern.search(base):
            return kind
    return MARKER


def kinds(labels, parameters=None):
    """The kind of every point of a capture, from its POINT parameters where given, else its name.

    Parameters
    ----------
    labels : sequence of str
    parameters : dict or None
        The capture's C3D parameters.

    Returns
    -------
    tuple of str
        :func:`kind_of` per label.

    Examples
    --------
    >>> kinds(["LASI", "LHJC", "LFEO", "LHipAngles", "Jim:RKNE"])
    ('marker', 'model', 'model', 'angle', 'marker')
    >>> kinds(["A", "B"], {"POINT": {"MOMENTS": ("B",)}})
    ('marker', 'moment')
    """
    listed = _listed(parameters)
    return tuple(kind_of(label, listed) for label in labels)


# joint -> label stems of the lab pipeline's centre of it, preferred first: joint centres
# (Plug-in Gait's ?HJC, pyCGM2's ?HJC_CGM_2.4), else Plug-in Gait's bone points (?FEP = hip,
# ?FEO = knee, ?TIO = ankle)
LAB_CENTRES = {"Hip": ("HJC", "FEP"), "Knee": ("KJC", "FEO"), "Ankle": ("AJC", "TIO")}
# joint -> Motion Analysis' virtual point of its centre, V + side + this
MAC_CENTRES = {"Hip": "HI", "Knee": "KN", "Ankle": "AN"}


def lab_centre(capture, side, joint):
    """The joint centre a lab pipeline stored in a capture: ``?HJC``/``?KJC``/``?AJC``, pyCGM2's
    ``*_CGM_2.4``, else Plug-in Gait's bone points, else Motion Analysis' virtual centre described
    ``V_R.Knee_JC`` (the dynamic one, not ``..._JC_Static``), else the first labelled ``VRKN``.

    Parameters
    ----------
    capture : Capture
    side : {'L', 'R'}
    joint : {'Hip', 'Knee', 'Ankle'}

    Returns
    -------
    (F, 3) ndarray or None
        Metres; None where the file has none.
    """
    from .markerset import normalise
    keys = [normalise(label) for label in capture.labels]
    for stem in LAB_CENTRES[joint]:
        for k, key in enumerate(keys):
            if key.startswith(side + stem):
                return capture.positions[:, k]
    named = normalise(f"V_{side}.{joint}_JC")
    for k, text in enumerate(capture.point_descriptions):
        if normalise(text) == named:
            return capture.positions[:, k]
    virtual = f"V{side}{MAC_CENTRES[joint]}"
    for k, key in enumerate(keys):
        if key == virtual:
            return capture.positions[:, k]
    return None
