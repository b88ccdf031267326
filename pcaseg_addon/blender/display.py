"""Show a result in the viewport: parts, protrusion or the first component as colours.

A corner colour attribute ``pcaseg_display`` is made the active colour attribute and the
3D viewports' Solid shading shows it (colour type "Attribute"); a legend (the parts'
swatches, or the colour ramp with its minimum and maximum) is drawn over the viewports.
Each choice looks different from the others and from the part materials:

- Parts: the part colours with a dark line along every border between parts;
- Protrusion: a sequential ramp (dark blue = 0, yellow = most protruding);
- First component: a diverging ramp centred on 0 (blue below, grey at 0, red above).

Switching back to Off restores the user's shading and active colour attribute and removes
the attribute. The shading is also restored as soon as no object shows a result any more,
whatever happened to it (deleted, undone, cleared by a script): a depsgraph, undo and load
handler checks.
"""

import bpy
import numpy as np
from bpy.app.handlers import persistent

from .. import plots
from . import mesh_data, results

DISPLAY_ATTRIBUTE = results.DISPLAY_ATTRIBUTE
BORDER_DARKNESS = 0.15  # part colour scale at the corners on a border between parts
# The dark border band is this many vertex rings wide per 100 faces along the mesh's side
# (sqrt of the face count), so that it reads as a line at any resolution.
BORDER_RINGS_PER_100 = 1.5

# What is shown now: {"object": name, "shading": "TYPE|COLOR_TYPE", "legend": dict}, or None.
_shown = None


def ramp(values):
    """(n, 4) linear RGBA of the sequential ramp for values in [0, 1]."""
    return _linear(plots.srgb_ramp(values))


def diverging(values):
    """(n, 4) linear RGBA of the diverging ramp for values in [-1, 1]."""
    return _linear(plots.srgb_diverging(values))


def _linear(srgb):
    linear = plots.to_linear(srgb)
    return np.column_stack([linear, np.ones(len(linear))])


def _face_attribute(mesh, name, dtype):
    if name in mesh.attributes:
        return results.face_values(mesh, name, dtype)
    return np.zeros(len(mesh.polygons), dtype)


def _colour_indices(obj, n):
    """The palette index of nodes 0..n-1 (the parts' colour_index)."""
    index = list(range(n))
    for p in obj.pcaseg.parts:
        if p.label < n:
            index[p.label] = p.colour_index
    return index


def _parts_legend(obj, n):
    names = {p.label: p.name for p in obj.pcaseg.parts}
    return dict(title="Parts", swatches=[(names.get(k, f"Part {k}"), plots.srgb_colour(c))
                                         for k, c in enumerate(_colour_indices(obj, n))])


def part_renamed(obj):
    """Keep the Parts legend's names up to date."""
    if _shown is not None and _shown["object"] == obj.name and obj.pcaseg.display == "PARTS":
        _shown["legend"] = _parts_legend(obj, len(_shown["legend"]["swatches"]))
        _redraw()


def topology(mesh):
    """(corner_face, corner_vertex) of an Object Mode mesh: what corner_colours reads of
    it besides the attributes (a caller that redraws often, Move Cut, keeps it)."""
    corner_vertex = np.empty(len(mesh.loops), np.int32)
    mesh.loops.foreach_get("vertex_index", corner_vertex)
    return mesh_data.loop_faces(mesh), corner_vertex


def corner_colours(obj, mode, corners=None):
    """(n_corners, 4) linear colours of obj's face corners for a display mode, and the
    legend that explains them; `corners`: topology(obj.data), if the caller has it."""
    mesh = obj.data
    corner_face, corner_vertex = corners if corners is not None else topology(mesh)
    if mode == "PARTS":
        # Every leaf of the part tree in its colour (the leaves are the parts at depth 1).
        name = results.LEAF_ATTRIBUTE if results.LEAF_ATTRIBUTE in mesh.attributes \
            else results.PART_ATTRIBUTE
        labels = _face_attribute(mesh, name, np.int32)
        n = int(labels.max(initial=0)) + 1
        palette = np.array([results.part_colour(k) for k in _colour_indices(obj, n)],
                           np.float32)
        corner_label = labels[corner_face]
        # A vertex whose faces belong to more than one part is on a border: its corners'
        # labels are not all equal, i.e. count * sum(l^2) > sum(l)^2 (whole numbers, so
        # exact; bincount, not the far slower minimum.at/maximum.at: Move Cut redraws
        # this live). The band grows from there ring by ring (vertex -> faces -> vertices).
        nv = len(mesh.vertices)
        count = np.bincount(corner_vertex, minlength=nv).astype(np.float64)
        total = np.bincount(corner_vertex, corner_label, minlength=nv)
        square = np.bincount(corner_vertex, corner_label.astype(np.float64) ** 2, minlength=nv)
        band = count * square > total * total
        rings = int(round(BORDER_RINGS_PER_100 * np.sqrt(len(mesh.polygons)) / 100))
        for _ in range(rings):
            touched = np.zeros(len(mesh.polygons), bool)
            touched[corner_face[band[corner_vertex]]] = True
            band[corner_vertex[touched[corner_face]]] = True
        colours = palette[corner_label]
        colours[band[corner_vertex], :3] *= BORDER_DARKNESS
        return colours, _parts_legend(obj, n)
    if mode == "PROTRUSION":
        p = _face_attribute(mesh, results.PROTRUSION_ATTRIBUTE, np.float32)
        lo, hi = (float(p.min()), float(p.max())) if len(p) else (0.0, 0.0)
        legend = dict(title="Protrusion", ramp=plots.srgb_ramp(np.linspace(0, 1, 32)),
                      ticks=[(0.0, f"{lo:.2f} min"), (1.0, f"{hi:.2f} max")])
        span = hi - lo
        return ramp((p - lo) / span if span > 0 else np.zeros_like(p))[corner_face], legend
    c1 = _face_attribute(mesh, results.C1_ATTRIBUTE, np.float32)
    lo, hi = (float(c1.min()), float(c1.max())) if len(c1) else (0.0, 0.0)
    scale = max(abs(lo), abs(hi)) or 1.0
    # The bar spans min..max of the diverging ramp, so 0 sits where the colours turn.
    ticks = [(0.0, f"{lo:.2f} min"), (1.0, f"{hi:.2f} max")]
    zero = -lo / (hi - lo) if hi > lo else 0.5
    if 0.2 < zero < 0.8:
        ticks.insert(1, (zero, "0"))
    legend = dict(title="First component",
                  ramp=plots.srgb_diverging(np.linspace(lo, hi, 32) / scale), ticks=ticks)
    return diverging(c1 / scale)[corner_face], legend


def _areas():
    """The 3D Viewport areas of every open window (of the context's screen without one)."""
    wm = bpy.context.window_manager
    screens = [window.screen for window in wm.windows] if wm else []
    if not screens and getattr(bpy.context, "screen", None) is not None:
        screens = [bpy.context.screen]
    return [area for screen in screens for area in screen.areas if area.type == "VIEW_3D"]


def _viewports():
    return [area.spaces.active for area in _areas()]


def apply(obj, context=None, corners=None):
    """Show obj.pcaseg.display in the viewports (call in any mode); `corners`: see
    corner_colours."""
    global _shown
    state = obj.pcaseg
    mode = state.display
    legend = None
    with mesh_data.object_mode(obj):
        mesh = obj.data
        active = results.ActiveIndices(obj)
        if mode == "OFF":
            remove_attribute(mesh, state)
        else:
            if DISPLAY_ATTRIBUTE not in mesh.attributes:
                state.saved_active_colour = mesh.color_attributes.active_color_name or ""
            colours, legend = corner_colours(obj, mode, corners)
            attr = mesh.attributes.get(DISPLAY_ATTRIBUTE)
            if attr is None:
                attr = mesh.color_attributes.new(DISPLAY_ATTRIBUTE, "FLOAT_COLOR", "CORNER")
            attr.data.foreach_set("color", np.ascontiguousarray(colours, np.float32).ravel())
            mesh.color_attributes.active_color = attr
        active.restore()
        mesh.update()
    if mode == "OFF":
        saved, state.saved_shading = state.saved_shading, ""
        other = next((o for o in bpy.data.objects if o != obj and _showing(o)), None)
        if other is None:
            _restore_shading(saved)
            _shown = None
        elif _shown is None or _shown["object"] == obj.name:  # the legend follows the other
            _shown = dict(object=other.name, shading=saved or other.pcaseg.saved_shading,
                          legend=corner_colours(other, other.pcaseg.display)[1])
        return
    spaces = _viewports()
    if not state.saved_shading:
        shown_elsewhere = _shown is not None and _shown["object"] != obj.name
        if shown_elsewhere:  # the viewports already show another object's result
            state.saved_shading = _shown["shading"]
        elif spaces:
            state.saved_shading = f"{spaces[0].shading.type}|{spaces[0].shading.color_type}"
    for space in spaces:
        space.shading.type, space.shading.color_type = "SOLID", "VERTEX"
    _shown = dict(object=obj.name, shading=state.saved_shading, legend=legend)
    _redraw()


def _restore_shading(saved):
    if not saved:
        return
    kind, colour = saved.split("|")
    for space in _viewports():
        if (space.shading.type, space.shading.color_type) == ("SOLID", "VERTEX"):
            space.shading.type, space.shading.color_type = kind, colour
    _redraw()


def remove_attribute(mesh, state):
    """Remove the display colours from mesh and make the user's colour attribute active again."""
    attr = mesh.attributes.get(DISPLAY_ATTRIBUTE)
    if attr is not None:
        mesh.attributes.remove(attr)
        saved = mesh.color_attributes.get(state.saved_active_colour)
        if saved is not None:
            mesh.color_attributes.active_color = saved
    state.saved_active_colour = ""


def switch_off(obj, context=None):
    """Back to the user's shading, without calling the property's update callback; returns
    what was shown (give it to ``show`` to show it again)."""
    shown = obj.pcaseg.display
    if shown != "OFF":
        obj.pcaseg["display"] = 0
        apply(obj)
    return shown


def show(obj, mode):
    """Show `mode` ("OFF", "PARTS", ...) through the property (its update applies it)."""
    if mode != "OFF":
        obj.pcaseg.display = mode


def _showing(obj):
    return (obj is not None and obj.type == "MESH" and obj.users > 0
            and obj.pcaseg.display != "OFF" and DISPLAY_ATTRIBUTE in obj.data.attributes)


@persistent
def _check(*_args):
    """After any change: if the object shown is gone or no longer shown, give the
    viewports their shading back (or follow it when it was only renamed)."""
    global _shown
    if _shown is None:
        return
    if _showing(bpy.data.objects.get(_shown["object"])):
        return
    obj = next((o for o in bpy.data.objects if _showing(o)), None)
    if obj is not None:
        _shown["object"] = obj.name
        return
    saved, _shown = _shown["shading"], None
    _restore_shading(saved)


@persistent
def _loaded(*_args):
    """A new file brings its own screens: forget the old one's state, look again."""
    global _shown
    _shown = None
    _rescan()


@persistent
def _rescan(*_args):
    """After an undo or redo step: find the object shown, if any."""
    global _shown
    obj = next((o for o in bpy.data.objects if _showing(o)), None)
    if obj is None:
        _check()
        return
    try:
        _, legend = corner_colours(obj, obj.pcaseg.display)
    except Exception:  # an object in Edit Mode or half-restored: no legend then
        legend = None
    _shown = dict(object=obj.name, shading=obj.pcaseg.saved_shading, legend=legend)


def shown():
    """(object name, legend) of what the viewports show now, or None."""
    return None if _shown is None else (_shown["object"], _shown["legend"])


def _redraw():
    for area in _areas():
        area.tag_redraw()


# --- the legend --------------------------------------------------------------------------

_draw_handle = None


def _draw_legend():
    if _shown is None or not _shown["legend"]:
        return
    space = bpy.context.space_data
    if space is None or (space.shading.type, space.shading.color_type) != ("SOLID", "VERTEX"):
        return
    from . import legend

    legend.draw(bpy.context, _shown["legend"])


_HANDLERS = (("depsgraph_update_post", _check), ("undo_post", _rescan), ("redo_post", _rescan),
             ("load_post", _loaded))


def register():
    global _draw_handle
    _draw_handle = bpy.types.SpaceView3D.draw_handler_add(_draw_legend, (), "WINDOW", "POST_PIXEL")
    for name, fn in _HANDLERS:
        getattr(bpy.app.handlers, name).append(fn)


def unregister():
    global _draw_handle, _shown
    for name, fn in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn in handlers:
            handlers.remove(fn)
    if _draw_handle is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_draw_handle, "WINDOW")
        _draw_handle = None
    _shown = None
