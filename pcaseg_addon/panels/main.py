import bpy

from ..blender import run
from ..parameters import PANEL
from ..properties import OUTPUTS

# Share of a results row for the part's name (indented by level); its share of the area
# has the rest. The active part's face count is under the list: with a third column,
# "Part 2.1" was cut to "Pa..." at the default sidebar width.
NAME_COLUMN = 0.72


class _PCASegPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "PCASeg"

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "MESH"


class PCASEG_PT_main(_PCASegPanel, bpy.types.Panel):
    """Decompose the active mesh into a body and parts"""

    bl_label = "PCASeg"

    @classmethod
    def poll(cls, context):
        return True  # also shown without a mesh, to say what to select

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        reason = run.why_not_decomposable(obj)
        if obj is None or obj.type != "MESH":
            layout.label(text=reason, icon="INFO")
            return
        settings = obj.pcaseg
        col = layout.column(align=True)  # full-width sliders: the sidebar is narrow
        for p in PANEL:
            if not p.advanced:
                col.prop(settings, p.name)
        row = layout.row(align=True)
        row.scale_y = 1.4
        row.operator("pcaseg.decompose", icon="MOD_EXPLODE")
        clear = row.row(align=True)
        clear.ui_units_x = 3.5
        clear.operator("pcaseg.clear", text="Clear")
        if reason:
            layout.label(text=reason, icon="ERROR")


class PCASEG_PT_advanced(_PCASegPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_parent_id = "PCASEG_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        # Full-width widgets with the name inside: the sidebar is too narrow for a label
        # column (property split cut "Base Patches" to "Base Patc..." at its default width).
        settings = context.active_object.pcaseg
        layout = self.layout
        for p in PANEL:
            if not p.advanced:
                continue
            if not p.auto_toggle:
                layout.prop(settings, p.name)
                continue
            row = layout.row(align=True)
            toggle = row.row(align=True)
            toggle.ui_units_x = 2.5  # the value keeps the width its name needs
            toggle.prop(settings, p.auto_toggle[0], text="Auto", toggle=True)
            sub = row.row(align=True)
            sub.enabled = not getattr(settings, p.auto_toggle[0])
            sub.prop(settings, p.name)
        layout.label(text="Write")
        col = layout.column(align=True)
        for name, _, _ in OUTPUTS:
            sub = col.row()
            # Part groups only mean something over leaf groups of a tree below level 1.
            sub.enabled = name != "part_groups" or (settings.write_vertex_groups
                                                    and settings.depth > 1)
            sub.prop(settings, "write_" + name)


def _below(part, node):
    """part is shown below node in the tree: one of its sub-parts, or a piece of the body
    (the level-1 parts stand beside the body, not below it)."""
    return part.parent == node.label and (node.label > 0 or part.level > 1)


class PCASEG_UL_parts(bpy.types.UIList):
    """The part tree: colour, name (editable) and share of the area of each node"""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        # The name side gets the room: the share of the area is a short number.
        split = layout.split(factor=NAME_COLUMN)
        row = split.row(align=True)
        # Indented by level (the parts under the body one step in), with a triangle that
        # folds a node's sub-parts away; a tree of one level needs neither.
        if any(p.level > 1 for p in data.parts):
            if item.level > 1:  # narrower than an icon a level: names stay whole
                row.separator(factor=1.5 * (item.level - 1))
            if any(_below(p, item) for p in data.parts):
                row.prop(item, "expanded", text="", emboss=False,
                         icon="DISCLOSURE_TRI_DOWN" if item.expanded else "DISCLOSURE_TRI_RIGHT")
            elif item.level > 0:
                row.label(icon="BLANK1")
        swatch = row.row()
        swatch.enabled = False  # the colour belongs to the material; shown, not edited here
        swatch.ui_units_x = 1
        swatch.prop(item, "colour", text="")
        row.prop(item, "name", text="", emboss=False)
        split.label(text=f"{100 * item.area_fraction:.1f}%")

    def filter_items(self, context, data, propname):
        """Hide the sub-parts of folded nodes (and, with a name filter, non-matching ones);
        each node's sub-parts are shown right under it."""
        parts = getattr(data, propname)
        shown = [True] * len(parts)
        children = [[] for _ in parts]
        for i, part in enumerate(parts):  # parents come before their children
            p = part.parent
            if 0 <= p < len(parts) and _below(part, parts[p]):
                shown[i] = shown[p] and parts[p].expanded
                children[p].append(i)
        flags = [self.bitflag_filter_item if s else 0 for s in shown]
        if self.filter_name:
            by_name = bpy.types.UI_UL_list.filter_items_by_name(
                self.filter_name, self.bitflag_filter_item, parts, "name")
            flags = [f & n for f, n in zip(flags, by_name)]
        # Nodes are numbered level by level (the level-1 parts first, as in the part
        # attribute); the list shows them depth first, Part 1.1 under Part 1.
        roots = [i for i, part in enumerate(parts)
                 if not (0 <= part.parent < len(parts) and _below(part, parts[part.parent]))]
        order, stack = [], roots[::-1]
        while stack:
            i = stack.pop()
            order.append(i)
            stack.extend(children[i][::-1])
        new_index = [0] * len(parts)
        for position, i in enumerate(order):
            new_index[i] = position
        return flags, new_index


class PCASEG_PT_results(_PCASegPanel, bpy.types.Panel):
    bl_label = "Results"
    bl_parent_id = "PCASEG_PT_main"

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "MESH" and obj.pcaseg.has_result

    def draw(self, context):
        settings = context.active_object.pcaseg
        layout = self.layout
        head = layout.split(factor=NAME_COLUMN)
        head.label(text="Part")
        head.label(text="Area")
        layout.template_list("PCASEG_UL_parts", "", settings, "parts", settings, "active_part",
                             rows=min(max(len(settings.parts), 2), 8))
        if 0 <= settings.active_part < len(settings.parts):
            part = settings.parts[settings.active_part]
            layout.label(text=f"{part.name}: {part.n_faces:,} faces")
            if part.label > 0:  # Move Cut as a slider: the border follows it live
                row = layout.row()
                row.enabled = context.active_object.mode != "EDIT"
                row.prop(settings, "cut_offset", slider=True, text=f"Cut of {part.name}")
        layout.prop(settings, "display")
        row = layout.row(align=True)
        node = settings.parts[settings.active_part].label \
            if 0 <= settings.active_part < len(settings.parts) else 0
        row.operator("pcaseg.select_part", icon="RESTRICT_SELECT_OFF").part = node
        row.operator("pcaseg.split_parts", icon="MOD_EDGESPLIT").node = node
        # Its blend width is with the other settings, under Advanced.
        layout.operator("pcaseg.create_armature", icon="ARMATURE_DATA")
        draw_edit_tools(layout, context)
        ev = settings.explained_variance
        box = layout.box()
        box.label(text="PCA explained variance")
        col = box.column(align=True)
        for i in range(3):
            row = col.row()
            row.label(text=f"PC{i + 1}")
            row.label(text=f"{100 * ev[i]:.1f}%")
        if settings.pca_image is not None:
            row = box.row(align=True)
            row.operator("pcaseg.show_plot", text="PCA Plot", icon="IMAGE_DATA").kind = "pca"
            row.operator("pcaseg.show_plot", text="Protrusion", icon="IMAGE_DATA").kind = "protrusion"
        box.label(text=f"Time: {settings.seconds:.2f} s")
        # Labels do not wrap: break the notes into lines that fit the sidebar.
        width = context.region.width - 90 * context.preferences.system.ui_scale  # icon, margins, tabs
        for note in settings.report.splitlines():
            for i, line in enumerate(wrap(note, width)):
                layout.label(text=line, icon="INFO" if i == 0 else "BLANK1")


def draw_edit_tools(layout, context):
    """The hand-edit operators (also in the Edit Mode Face menu): fix a result in place."""
    col = layout.column(align=True)
    row = col.row(align=True)
    row.operator("pcaseg.merge_parts", icon="AUTOMERGE_OFF")
    row.operator("pcaseg.split_part", text="Split Here", icon="SCULPTMODE_HLT")
    # Whole rows: "Re-decompose Part" is cut at half the default sidebar width.
    col.operator("pcaseg.move_cut", icon="ARROW_LEFTRIGHT")
    col.operator("pcaseg.redecompose_part", icon="FILE_REFRESH")
    if context.mode == "EDIT_MESH":
        row = col.row(align=True)
        row.operator("pcaseg.assign_to_part", text="Assign", icon="FACESEL")
        row.operator("pcaseg.assign_to_part", text="New Part", icon="ADD").new_part = True


def wrap(text, width):
    """Lines of text no wider than width pixels in the UI font, broken between words."""
    import blf

    prefs = bpy.context.preferences
    # The UI draws its font at `points` scaled by the display's dpi (72 is scale 1).
    if bpy.app.version >= (4, 0, 0):
        blf.size(0, prefs.ui_styles[0].widget.points)
    else:
        blf.size(0, prefs.ui_styles[0].widget.points, 72)
    scale = getattr(prefs.system, "dpi", 72 * prefs.system.ui_scale) / 72
    lines, line = [], ""
    for word in text.split():
        candidate = f"{line} {word}" if line else word
        if line and blf.dimensions(0, candidate)[0] * scale > width:
            lines.append(line)
            line = word
        else:
            line = candidate
    return lines + [line] if line else lines


classes = (PCASEG_PT_main, PCASEG_PT_advanced, PCASEG_UL_parts, PCASEG_PT_results)
register, unregister = bpy.utils.register_classes_factory(classes)
