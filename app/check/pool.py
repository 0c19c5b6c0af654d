"""Reading and judging answers in worker processes with an enforced time budget.

The whole job on user text, parsing included, runs in a worker of ``app.workers`` (never in a
request thread): a runaway is stopped, not awaited, and a crowd beyond the pool's queue gets
"busy" (503) at once. The request is answered from the numeric verdict the worker reported first
when the symbolic one does not come back within the budget.
"""

from app.check.judge import judge
from app.check.vocabulary import parse
from app.grammar.parser import plain
from app.workers import Busy, WorkerPool, report, shared_pool

BUDGET = 1.0  # seconds for reading and judging one answer, enforced
SIZE = 2  # workers: the machine has 2 cores
QUEUE = 16  # checks waiting beyond those running: at most QUEUE / SIZE budgets of waiting (8 s)
CheckerBusy = Busy


def read_and_judge(answer: str, expected, context, names: dict | None = None) -> dict:
    """In a worker: parse the answer text (in vocabulary `names`, default the exam's), then judge it.

    Reports what it has as it goes: the answer as read, then the numeric verdict.
    """
    expr = parse(answer, names)
    read_as = {"answer_read_as": plain(expr)}  # in the grammar it was read with: log, Abs, E parse back
    report(read_as)
    verdict = judge(expr, expected, context, report=lambda v: report({**read_as, **v}))
    return {**read_as, **verdict}


def pool() -> WorkerPool:
    """The process-wide checking pool, created on first use and closed at exit."""
    return shared_pool("check", size=SIZE, queue=QUEUE)


def warm_in_background() -> None:
    """Start one worker in a thread, so that the first check does not pay the cold start."""
    pool().warm_in_background()
