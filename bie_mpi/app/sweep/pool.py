"""Which task a sweep worker of the local runner (app.sweep.runner) runs next: the tasks not yet given out,
one pool per petsc_options group, each task dealt when a worker asks for its next."""
from .spec import FRICTION_KEY, geometry, spec_case


class TaskPool:
    """The tasks of one petsc_options group not yet given to a worker (a worker starts PETSc once). A worker
    that asks gets the longest left by the estimates among those on the mesh of its last task (it keeps that
    mesh's static rows: app.sweep.tasks.StaticRows), else the longest left: longest first as the workers free
    up, so they end within about one short task of each other whatever the estimates' error (dealt once in
    advance, the seed sweep's two workers ended up to 17 s apart: docs/performance.md, "The seed sweep")."""

    def __init__(self, todo, seconds, geometry):
        self.left, self.seconds, self.geometry = list(todo), seconds, geometry   # [(task, params)], {task: s}, {task: key}

    def __len__(self):
        return len(self.left)

    def take(self, after=None):
        """(task, params) for a worker whose last task was `after` (None: it has run none), out of the pool."""
        same = [tp for tp in self.left if after is not None and self.geometry[tp[0]] == self.geometry[after]]
        pick = max(same or self.left, key=lambda tp: (self.seconds[tp[0]], -tp[0]))
        self.left.remove(pick)
        return pick

    def give_back(self, task_id, params):
        self.left.append((task_id, params))


def task_pools(spec, base, todo, seconds):
    """One TaskPool per petsc_options of the tasks `todo`, in task order of their first tasks."""
    first = next((f for f in spec[FRICTION_KEY] if f is not None), None)
    groups, keys = {}, {}
    for t, p in todo:
        case = spec_case(spec, base, p, first)
        groups.setdefault(case["petsc_options"], []).append((t, p))
        keys[t] = geometry(case)
    return [TaskPool(group, seconds, keys) for group in groups.values()]
