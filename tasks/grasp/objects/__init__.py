"""Object sets of the grasp task: the procedural training family, the paper's construction tools, your own.

``load_object_set("random")`` (training, indices 0-899), ``"random_heldout"`` (900-999), ``"tools"`` (the
six test tools), ``"tools_all"`` (all 18), ``"tools_train"`` (the 12 others), ``"tools_select"`` (those 12 and six
more flat and clamp tools, for choosing between policies), ``"tools_shapes"`` (eight validation tools in four
kinds the others lack: offset blades, bent bars, long flat bodies, frames), ``"tools_heldout"`` (eight more of
those kinds that no choice looks at), ``"tools_fresh"`` (eight more, drawn once that set had been read four times) or ``"dir:PATH"`` (a folder of OBJ/STL/MJCF files). Every object rests in its own frame's orientation with its origin at the centre of
its bounding box; ``add_to_body`` puts it into an ``MjSpec``.
"""

from skillforge.tasks.grasp.objects.model import GeomPart, ObjectModel
from skillforge.tasks.grasp.objects.object_set import SPECS, ObjectSet, load_object_set
from skillforge.tasks.grasp.objects.tools import (
    ALL_TOOLS,
    CATEGORIES,
    SELECTION_CATEGORIES,
    SELECTION_TOOLS,
    TEST_TOOLS,
    TRAIN_TOOLS,
)

__all__ = ["ALL_TOOLS", "CATEGORIES", "SELECTION_CATEGORIES", "SELECTION_TOOLS", "SPECS", "TEST_TOOLS", "TRAIN_TOOLS",
           "GeomPart", "ObjectModel", "ObjectSet", "load_object_set"]
