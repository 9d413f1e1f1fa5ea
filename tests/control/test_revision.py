"""A re-recorded controller reference comes with a new controller revision."""

from __future__ import annotations

import hashlib
from pathlib import Path

from reactdsl.control.revision import CONTROLLER_REVISION

REFERENCE = Path(__file__).resolve().parent / "data" / "controller_reference.npz"

# SHA-256 of the reference as recorded by each revision's controller; a revision whose
# change left the reference as it was repeats the digest of the one before
DIGESTS = {
    1: "f9ab55d2c5cfe3beae6057ce3fa8bf46e06137aa857950d9e8446e6880f6a427",
    2: "f9ab55d2c5cfe3beae6057ce3fa8bf46e06137aa857950d9e8446e6880f6a427",
    3: "f9ab55d2c5cfe3beae6057ce3fa8bf46e06137aa857950d9e8446e6880f6a427",
    4: "f9ab55d2c5cfe3beae6057ce3fa8bf46e06137aa857950d9e8446e6880f6a427",
    5: "f9ab55d2c5cfe3beae6057ce3fa8bf46e06137aa857950d9e8446e6880f6a427",
}


def test_reference_belongs_to_this_revision():
    digest = hashlib.sha256(REFERENCE.read_bytes()).hexdigest()
    assert CONTROLLER_REVISION in DIGESTS, (
        f"controller revision {CONTROLLER_REVISION} has no reference digest here; add "
        f"{CONTROLLER_REVISION}: {digest!r} to DIGESTS")
    assert digest == DIGESTS[CONTROLLER_REVISION], (
        "the controller reference was re-recorded: the controllers' results changed, so bump "
        "CONTROLLER_REVISION in reactdsl/control/revision.py (data sets of the old "
        f"controllers must not resume) and add its digest {digest!r} to DIGESTS")


def test_old_results_stand_only_where_no_change_since_reaches(tmp_path) -> None:
    from reactdsl.control.revision import same_results
    from reactdsl.spec import load_task
    from reactdsl.world.assemble import assemble

    tasks = Path(__file__).resolve().parents[2] / "tasks"
    lever = assemble(load_task(tasks / "lever.yaml"), tasks)
    dual = assemble(load_task(tasks / "dual.yaml"), tasks)
    now = CONTROLLER_REVISION
    assert same_results(now, lever) and same_results(now, dual)
    # revision 4 changed the worlds joined from several robot URDFs only
    assert same_results(3, lever) and not same_results(3, dual)
    # revision 5 the worlds where a held object has placements with supports
    delta = assemble(load_task(tasks / "delta.yaml"), tasks)
    assert same_results(4, lever) and not same_results(4, delta)
    assert not same_results(4, dual)
    for bad in (2, 1, 0, None, "3", True, now + 1):
        assert not same_results(bad, lever)
