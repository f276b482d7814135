"""The ISR cost model's load/store timing rules (tools/qemu/isr_cost.py)
against the examples of the Cortex-M4 TRM, DDI 0439B section 3.3.2 (the
same text as the Cortex-M3 TRM, DDI 0337I 3.3.2): the address-dependency
stall and the PC-relative load's fetch contention (charged in the budget
figure) and the pipelining of neighbouring loads and stores (credited
only in the informational figure).

Run from the repository root:
    /usr/bin/python3 -m unittest discover -s tests/tools -p 'test_*.py'
"""

import os
import sys
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tools", "qemu"))

import isr_cost  # noqa: E402


def seq(*lines):
    """'mnem ops' lines as the (mnemonic, operands) pairs objdump gives."""
    out = []
    for ln in lines:
        m, _, ops = ln.partition(" ")
        out.append((m, ops.strip()))
    return out


def cycles(lines, pipelined):
    """Total cycles of a straight sequence (no branch), the first
    instruction entered after a taken branch."""
    total, prev = 0, None
    for cur in seq(*lines):
        total += isr_cost.weight(cur[0], cur[1], False) + isr_cost.penalty(prev, cur)
        if pipelined:
            total -= isr_cost.pipelined_credit(prev, cur)
        prev = cur
    return total


class PipelinedExamples(unittest.TestCase):
    """The TRM's "normally N cycles total" examples (zero-wait memory)."""

    def test_two_loads(self):
        # LDR R0,[R1]; LDR R1,[R2]: normally three cycles total
        self.assertEqual(cycles(["ldr r0, [r1]", "ldr r1, [r2]"], True), 3)

    def test_load_then_store_imm(self):
        # LDR R0,[R1,R2]; STR R0,[R3,#20]: normally three cycles total
        self.assertEqual(cycles(["ldr r0, [r1, r2]", "str r0, [r3, #20]"], True), 3)

    def test_load_then_store_reg(self):
        # LDR R0,[R1,R2]; STR R1,[R3,R2]: normally three cycles total
        self.assertEqual(cycles(["ldr r0, [r1, r2]", "str r1, [r3, r2]"], True), 3)

    def test_three_loads(self):
        # LDR R0,[R1,R5]; LDR R1,[R2]; LDR R2,[R3,#4]: normally four cycles
        self.assertEqual(cycles(["ldr r0, [r1, r5]", "ldr r1, [r2]", "ldr r2, [r3, #4]"],
                                True), 4)

    def test_dependent_load_not_pipelined(self):
        # the first LDR's destination forms the next address: no credit
        self.assertEqual(cycles(["ldr r1, [r2]", "ldr r5, [r1]"], True), 4)

    def test_store_imm_is_one_cycle(self):
        # STR Rx,[Ry,#imm] is always one cycle (write buffer)
        self.assertEqual(cycles(["str r3, [r4, #8]"], True), 1)
        self.assertEqual(cycles(["strh.w r1, [sp, #8]"], True), 1)

    def test_nothing_after_a_store(self):
        # nothing can be pipelined after a store
        self.assertEqual(cycles(["str r1, [r3, r2]", "ldr r0, [r4]"], True), 4)

    def test_ldrd_not_pipelined(self):
        # LDRD and STRD pipeline with neither neighbour
        self.assertEqual(cycles(["ldr r0, [r1]", "ldrd r2, r3, [r4]"], True), 5)


class UpperBoundPenalties(unittest.TestCase):
    """Charged in the budget figure on top of table 3-1."""

    def test_address_from_previous_alu(self):
        # an address formed from the result of the data-processing
        # instruction just before stalls one cycle
        self.assertEqual(cycles(["adds r1, r2, r3", "ldr r0, [r1]"], False), 1 + 2 + 1)
        self.assertEqual(cycles(["add.w r3, r4, #28", "str r0, [r2, r3]"], False), 1 + 2 + 1)
        self.assertEqual(cycles(["sub sp, #24", "str r0, [sp, #4]"], False), 1 + 2 + 1)

    def test_independent_address(self):
        self.assertEqual(cycles(["adds r1, r2, r3", "ldr r0, [r2]"], False), 1 + 2)
        # the stored register is data, not address
        self.assertEqual(cycles(["adds r1, r2, r3", "str r1, [r2]"], False), 1 + 2)

    def test_long_multiply_writes_both(self):
        # SMLAL writes RdLo and RdHi; ip is r12
        self.assertEqual(cycles(["smlal r1, ip, r2, r3", "ldr r0, [r12]"], False), 1 + 2 + 1)
        self.assertEqual(cycles(["smlal r1, ip, r2, r3", "ldr r0, [ip, #4]"], False), 1 + 2 + 1)

    def test_compare_writes_nothing(self):
        self.assertEqual(cycles(["cmp r1, #0", "ldr r0, [r1]"], False), 1 + 2)

    def test_load_is_not_data_processing(self):
        # a load feeding the next address is the pipelining rule's case
        # (no credit), not the stall's
        self.assertEqual(cycles(["ldr r1, [r2]", "ldr r0, [r1]"], False), 4)

    def test_pc_relative_load(self):
        # LDR Rx,[PC,#imm] might add a cycle (fetch contention)
        self.assertEqual(cycles(["ldr r3, [pc, #244]"], False), 3)

    def test_push_after_sp_change(self):
        self.assertEqual(cycles(["sub sp, #8", "push {r4, lr}"], False), 1 + 3 + 1)

    def test_register_names(self):
        self.assertEqual(isr_cost.regs("ip, sl, fp, [sp, lr]"),
                         {"r12", "r10", "r11", "sp", "lr"})


if __name__ == "__main__":
    unittest.main()
