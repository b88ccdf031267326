import time

import bpy

from ..blender import run

# Each status-bar change redraws the window (all of it with software OpenGL), which costs
# the worker thread CPU time: change it only when its text changes, at most this often.
# Measured on the 99k-face feline under Xvfb (bench/ui_progress.py --repeat 3, same load):
# window/headless 1.35 at 0.25 s against 1.17 at 1.0 s (100 iterations), 1.37 against 1.22
# at 4,000 iterations.
STATUS_INTERVAL = 1.0
# How often the modal handler looks at the worker: the end of the job is seen at most
# this late, twice (once to say "writing", once to write).
TICK = 0.05
# How long the finished summary or the cancel message stays in the status bar.
MESSAGE_SECONDS = 10.0

# Events that only move the view: let them through while the job runs. Everything else
# is swallowed so that the mesh cannot change under the worker thread.
_NAVIGATION = {"MIDDLEMOUSE", "WHEELUPMOUSE", "WHEELDOWNMOUSE", "TRACKPADPAN",
               "TRACKPADZOOM", "MOUSEMOVE", "INBETWEEN_MOUSEMOVE", "NDOF_MOTION"}


class PCASEG_OT_decompose(bpy.types.Operator):
    """Split the selected meshes into a main body and salient parts (PCA decomposition)"""

    bl_idname = "pcaseg.decompose"
    bl_label = "Decompose"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, run.why_not_decomposable(context.active_object))

    def execute(self, context):
        """Scripts and the redo panel: run to the end, without a worker thread."""
        objects, skipped = run.targets(context)
        try:
            job = run.Job(objects)
        except Exception as exc:
            self.report({"ERROR"}, f"Could not read the mesh: {exc}")
            return {"CANCELLED"}
        job.start().wait()
        return self._finish(job, skipped, context)

    def draw(self, context):
        """The question before hand edits are dropped (Blender before 4.1: a dialog)."""
        question = getattr(self, "_question", "")
        if question:
            self.layout.label(text="Decompose Again?", icon="ERROR")
            self.layout.label(text=question)

    def invoke(self, context, event):
        """The button: run on a worker thread with progress; Esc cancels."""
        if bpy.app.background or context.window is None:  # no event loop to drive a modal
            return self.execute(context)
        objects, self._skipped = run.targets(context)
        edited = [o.name for o in objects if o.pcaseg.has_result and o.pcaseg.hand_edits]
        if edited:
            # Ask first; confirmed, it runs to the end without the worker thread.
            wm = context.window_manager
            question = f"The hand edits of {', '.join(edited)} will be lost"
            if bpy.app.version < (4, 1, 0):  # invoke_confirm has no title or message yet
                self._question = question
                return wm.invoke_props_dialog(self, width=360)
            return wm.invoke_confirm(self, event, title="Decompose Again?", icon="WARNING",
                                     confirm_text="Decompose", message=question)
        try:
            self._job = run.Job(objects).start()
        except Exception as exc:
            self.report({"ERROR"}, f"Could not read the mesh: {exc}")
            return {"CANCELLED"}
        wm = context.window_manager
        self._timer = wm.event_timer_add(TICK, window=context.window)
        self._shown, self._shown_at, self._writing = None, 0.0, False
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        self._status(context)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
        if event.type == "TIMER":
            if job.done and job.cancelled:
                self._stop(context)
                message = "Decompose cancelled; the mesh is unchanged"
                self.report({"WARNING"}, message)
                show_message(context, f"PCASeg: {message}")
                return {"CANCELLED"}
            if job.done and self._writing:
                self._stop(context)
                return self._finish(job, self._skipped, context)
            if job.done:  # say so first: writing blocks the window for a moment
                self._writing = True
                self._show(context, "PCASeg: writing the results…", force=True)
            else:
                self._status(context)
        if event.type in _NAVIGATION:
            return {"PASS_THROUGH"}
        return {"RUNNING_MODAL"}

    def _status(self, context):
        job = self._job
        percent = int(100 * job.fraction)
        self._show(context, f"PCASeg: {job.stage or 'starting'} {percent}%   (Esc to cancel)")

    def _show(self, context, text, force=False):
        """Set the status text (and the cursor's progress) if it changed, at most every
        STATUS_INTERVAL seconds."""
        now = time.perf_counter()
        if text == self._shown or (not force and now - self._shown_at < STATUS_INTERVAL):
            return
        self._shown, self._shown_at = text, now
        context.window_manager.progress_update(int(100 * self._job.fraction))
        context.workspace.status_text_set(text)

    def _stop(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        context.workspace.status_text_set(None)

    def _finish(self, job, skipped, context):
        try:
            done = job.finish()
        except Exception as exc:
            self.report({"ERROR"}, f"Could not write the results: {exc}")
            return {"CANCELLED"}
        for name, message in job.errors:
            self.report({"ERROR"}, f"{name}: {message}")
        for reason in skipped:
            self.report({"WARNING"}, f"Skipped: {reason}")
        for obj, result, seconds in done:
            for message in result.messages:
                self.report({"INFO"}, f"{obj.name}: {message}")
        summaries = [run.summary(obj, result, seconds) for obj, result, seconds in done]
        for text in summaries:
            self.report({"INFO"}, text)
        if summaries:
            show_message(context, "PCASeg: " + "; ".join(summaries))
        for area in bpy.context.screen.areas if bpy.context.screen else ():
            area.tag_redraw()
        return {"FINISHED"} if done else {"CANCELLED"}


def show_message(context, text, seconds=MESSAGE_SECONDS):
    """Show text in the status bar of context's window for a few seconds (a report alone
    only reaches the Info editor when a modal operator ends)."""
    window, workspace = context.window, context.workspace
    if window is None or workspace is None or bpy.app.background:
        return
    workspace.status_text_set(text)

    def clear():
        if window in bpy.context.window_manager.windows[:]:
            with bpy.context.temp_override(window=window):
                workspace.status_text_set(None)

    bpy.app.timers.register(clear, first_interval=seconds)


classes = (PCASEG_OT_decompose,)
register, unregister = bpy.utils.register_classes_factory(classes)
