"""Show a result in the viewport: parts, protrusion or the first component as colours.

A corner colour attribute ``pcaseg_display`` is made the active colour attribute and the
3D viewports' Solid shading shows it (colour type "Attribute"). Switching back to Off
restores the user's shading and active colour attribute and removes the attribute.
"""

import numpy as np

from .. import plots
from . import mesh_data, results

DISPLAY_ATTRIBUTE = results.DISPLAY_ATTRIBUTE


def ramp(values):
    """(n, 4) linear RGBA for values in [0, 1]."""
    linear = plots.to_linear(plots.srgb_ramp(values))
    return np.column_stack([linear, np.ones(len(linear))])


def face_colours(obj, mode):
    """(n_faces, 4) colours of obj's faces for a display mode."""
    mesh = obj.data

    def face_attribute(name, dtype):
        if name in mesh.attributes:
            return results.face_values(mesh, name, dtype)
        return np.zeros(len(mesh.polygons), dtype)

    if mode == "PARTS":
        # Every leaf of the part tree in its colour (the leaves are the parts at depth 1).
        name = results.LEAF_ATTRIBUTE if results.LEAF_ATTRIBUTE in mesh.attributes \
            else results.PART_ATTRIBUTE
        labels = face_attribute(name, np.int32)
        palette = np.array([results.part_colour(k) for k in range(int(labels.max(initial=0)) + 1)])
        return palette[labels]
    if mode == "PROTRUSION":
        return ramp(face_attribute(results.PROTRUSION_ATTRIBUTE, np.float32))
    c1 = face_attribute(results.C1_ATTRIBUTE, np.float32)
    span = float(c1.max() - c1.min()) if len(c1) else 0.0
    return ramp((c1 - c1.min()) / span if span > 0 else np.zeros_like(c1))


def _viewports(context):
    screen = getattr(context, "screen", None)
    if screen is None:
        return []
    return [area.spaces.active for area in screen.areas if area.type == "VIEW_3D"]


def apply(obj, context):
    """Show obj.pcaseg.display in the viewports (call in any mode)."""
    state = obj.pcaseg
    mode = state.display
    with mesh_data.object_mode(obj):
        mesh = obj.data
        active = results.ActiveIndices(obj)
        if mode == "OFF":
            _remove(mesh, state)
        else:
            if DISPLAY_ATTRIBUTE not in mesh.attributes:
                state.saved_active_colour = mesh.color_attributes.active_color_name or ""
            colours = face_colours(obj, mode)[mesh_data.loop_faces(mesh)]
            attr = mesh.attributes.get(DISPLAY_ATTRIBUTE)
            if attr is None:
                attr = mesh.color_attributes.new(DISPLAY_ATTRIBUTE, "FLOAT_COLOR", "CORNER")
            attr.data.foreach_set("color", colours.astype(np.float32).ravel())
            mesh.color_attributes.active_color = attr
        active.restore()
        mesh.update()
    for space in _viewports(context):
        shading = space.shading
        if mode == "OFF":
            if state.saved_shading:
                shading.type, shading.color_type = state.saved_shading.split("|")
            continue
        if not state.saved_shading:
            state.saved_shading = f"{shading.type}|{shading.color_type}"
        shading.type, shading.color_type = "SOLID", "VERTEX"
    if mode == "OFF":
        state.saved_shading = ""


def _remove(mesh, state):
    attr = mesh.attributes.get(DISPLAY_ATTRIBUTE)
    if attr is not None:
        mesh.attributes.remove(attr)
        saved = mesh.color_attributes.get(state.saved_active_colour)
        if saved is not None:
            mesh.color_attributes.active_color = saved
    state.saved_active_colour = ""


def switch_off(obj, context):
    """Back to the user's shading, without calling the property's update callback; returns
    what was shown (give it to ``show`` to show it again)."""
    shown = obj.pcaseg.display
    if shown != "OFF":
        obj.pcaseg["display"] = 0
        apply(obj, context)
    return shown


def show(obj, mode):
    """Show `mode` ("OFF", "PARTS", ...) through the property (its update applies it)."""
    if mode != "OFF":
        obj.pcaseg.display = mode
