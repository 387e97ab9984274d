"""The Cortex-M4F cycle model (bench/cycles.py) and the linked-text measure of a step
function (codegen.mcu.reachable_text) on the generated float controller."""
import pytest

from bench import common, cycles
from codegen import mcu

ASM = """\
\t.text
\t.align\t1
\t.global\tf
\t.type\tf, %function
f:
\t@ args = 0, pretend = 0
\tpush\t{r4, lr}
\tvmov.f32\ts16, s0
\tbl\tsinf
\tvmul.f32\ts0, s0, s16
.L2:
\tbl\tcosf
\tpop\t{r4, pc}
\t.size\tf, .-f
g:
\tbx\tlr
\t.size\tg, .-g
"""


def test_function_asm_cuts_one_function_and_removes_its_calls():
    lines, calls = cycles.function_asm(ASM, "f")
    assert calls == ["sinf", "cosf"]
    assert lines == ["push\t{r4, lr}", "vmov.f32\ts16, s0", "vmul.f32\ts0, s0, s16", ".L2:",
                     "pop\t{r4, pc}"]
    with pytest.raises(common.BenchError):
        cycles.function_asm(ASM, "h")


def test_mca_sees_the_latency_of_a_dependent_chain(tmp_path):
    """Dependent single-precision divisions (14 cycles on a Cortex-M4) and loads stall;
    independent ones issue about every cycle."""
    for op, dep, indep, lo in (("vdiv.f32", "s0, s0, s1", "s3, s1, s1", 10.0),
                               ("ldr", "r0, [r0]", "r1, [r0]", 1.5)):
        n_dep, _, cpi_dep = cycles.mca([f"{op} {dep}"] * 20, tmp_path)
        n_ind, _, cpi_ind = cycles.mca([f"{op} {indep}"] * 20, tmp_path)
        assert n_dep == n_ind == 20
        assert cpi_dep > lo and 1.0 <= cpi_ind < 1.1, op


def test_step_links_the_law_but_not_the_pure_function(tmp_path):
    src = common.GENERATED / "wmr_ctrl_exact_f.c"
    obj = tmp_path / "e.o"
    mcu._run(["arm-none-eabi-gcc", *mcu.CFLAGS, "-fcallgraph-info=su", "-I", common.GENERATED,
              "-c", src, "-o", obj])
    text, fns = mcu.reachable_text(obj, obj.with_suffix(".ci"), "wmr_ctrl_exact_step_f")
    assert fns[0] == "wmr_ctrl_exact_step_f" and len(fns) >= 2
    assert "wmr_ctrl_exact_f" not in fns
    total, _, _ = mcu.sizes(obj)
    pure, _ = mcu.reachable_text(obj, obj.with_suffix(".ci"), "wmr_ctrl_exact_f")
    assert 0 < text < total and text + pure > total
