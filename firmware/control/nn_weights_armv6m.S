/* hddservo_nn_weights for ARMv6-M (Cortex-M0+): the weight pass of the adaptive NN law, bit for
 * bit the C++ reference AdaptiveNnController::update_weights<false> (nn_weights.hpp has the
 * arithmetic). ARMv6-M has MULS only (32 x 32 -> low 32 bits): each exact 32 x 32 -> 64 product is
 * formed from 16-bit halves (4 MULS, 17/18 instructions, as fixed/mul.hpp's smul_v6m/umul_v6m).
 * Per node: 4 products (the dot term, the leakage's low and high words, the increment), 127
 * instructions. r0 = w (int64 Q59, row-major), r1 = const NnWeightFrame*; returns W^ . S (Q53) in
 * r0:r1. Registers in the node loop: r8 W_lo / the updated W_lo, r9 the updated W_hi, r10 gv_j,
 * r11 w, r12 gv; everything else on the stack. */
#if defined(__ARM_ARCH_6M__)
    .syntax unified
    .thumb
    .section .text.hddservo_nn_weights,"ax",%progbits
    .global hddservo_nn_weights
    .type hddservo_nn_weights, %function
    .thumb_func
/* frame offsets (NnWeightFrame) */
    .equ F_LEAK_M, 0
    .equ F_LEAK_S, 4
    .equ F_LEAK_NS, 8
    .equ F_LEAK_HALF, 12
    .equ F_INC_HALF, 16
    .equ F_S, 20
    .equ F_NS, 24
    .equ F_NV, 28
    .equ F_NX, 32
    .equ F_GV, 36
    .equ F_GX, 40
    .equ F_P32, 44
    .equ F_QSHIFT, 48
/* locals on the stack */
    .equ L_INNER, 0
    .equ L_M, 8
    .equ L_LEAK_HALF, 12
    .equ L_LS, 16
    .equ L_NLS, 20
    .equ L_INC_HALF, 24
    .equ L_S, 28
    .equ L_NS, 32
    .equ L_Q, 36
    .equ L_GV_END, 40
    .equ L_FRAME, 44
    .equ L_GX, 48
    .equ L_ROWS, 52
    .equ L_OUTER, 56
    .equ L_P32, 64
    .equ L_QSHIFT, 68
    .equ L_GXI, 72
    .macro copy from, to
    ldr     r4, [r1, #\from]
    str     r4, [sp, #\to]
    .endm
hddservo_nn_weights:
    push    {r4-r7, lr}
    mov     r4, r8
    mov     r5, r9
    mov     r6, r10
    mov     r7, r11
    push    {r4-r7}
    sub     sp, sp, #80
    mov     r11, r0
    movs    r2, #0
    str     r2, [sp, #L_OUTER]
    str     r2, [sp, #L_OUTER + 4]
    ldr     r4, [r1, #F_NX]
    cmp     r4, #0
    bgt     1f
    b       .Ldone
1:  str     r4, [sp, #L_ROWS]
    ldr     r4, [r1, #F_NV]
    cmp     r4, #0
    bgt     2f
    b       .Ldone
2:  copy    F_LEAK_M, L_M
    copy    F_LEAK_S, L_LS
    copy    F_LEAK_NS, L_NLS
    copy    F_LEAK_HALF, L_LEAK_HALF
    copy    F_INC_HALF, L_INC_HALF
    copy    F_S, L_S
    copy    F_NS, L_NS
    copy    F_GX, L_GX
    copy    F_P32, L_P32
    copy    F_QSHIFT, L_QSHIFT
    str     r1, [sp, #L_FRAME]
.Lrow:
    /* q_i = ((p32 gx_i + 2^29) >> 30) >> q_shift: p32, gx_i >= 0, the sum < 2^61 */
    ldr     r1, [sp, #L_GX]
    ldm     r1!, {r6}
    str     r1, [sp, #L_GX]
    str     r6, [sp, #L_GXI]
    ldr     r4, [sp, #L_P32]
    uxth    r2, r4
    lsrs    r3, r4, #16
    uxth    r5, r6
    lsrs    r1, r6, #16
    movs    r0, r2
    muls    r0, r5
    muls    r2, r1
    muls    r5, r3
    muls    r1, r3
    adds    r2, r2, r5
    movs    r5, #0
    adcs    r5, r5, r5
    lsls    r5, r5, #16
    lsls    r3, r2, #16
    lsrs    r2, r2, #16
    adds    r2, r2, r5
    adds    r0, r0, r3
    adcs    r1, r1, r2
    movs    r2, #1
    lsls    r2, r2, #29
    movs    r3, #0
    adds    r0, r0, r2
    adcs    r1, r1, r3
    lsrs    r0, r0, #30
    lsls    r1, r1, #2
    orrs    r0, r0, r1
    ldr     r2, [sp, #L_QSHIFT]
    lsrs    r0, r0, r2
    str     r0, [sp, #L_Q]
    /* r12 = gv, gv_end = gv + nv, inner = 0 */
    ldr     r1, [sp, #L_FRAME]
    ldr     r2, [r1, #F_GV]
    mov     r12, r2
    ldr     r3, [r1, #F_NV]
    lsls    r3, r3, #2
    adds    r2, r2, r3
    str     r2, [sp, #L_GV_END]
    movs    r0, #0
    str     r0, [sp, #L_INNER]
    str     r0, [sp, #L_INNER + 4]
.Lnode:
    mov     r0, r11
    ldm     r0!, {r4, r5}         /* W^: r4 lo, r5 hi */
    mov     r0, r12
    ldm     r0!, {r6}             /* gv_j */
    mov     r12, r0
    mov     r8, r4
    mov     r10, r6
    asrs    r7, r6, #1
    /* inner += W_hi (gv_j >> 1) */
    uxth    r2, r5
    asrs    r3, r5, #16
    uxth    r4, r7
    asrs    r1, r7, #16
    movs    r0, r2
    muls    r0, r4
    muls    r2, r1
    muls    r4, r3
    muls    r1, r3
    lsls    r3, r2, #16
    asrs    r2, r2, #16
    adds    r0, r0, r3
    adcs    r1, r1, r2
    lsls    r3, r4, #16
    asrs    r4, r4, #16
    adds    r0, r0, r3
    adcs    r1, r1, r4
    ldr     r2, [sp, #L_INNER]
    ldr     r3, [sp, #L_INNER + 4]
    adds    r2, r2, r0
    adcs    r3, r3, r1
    str     r2, [sp, #L_INNER]
    str     r3, [sp, #L_INNER + 4]
    /* low = umulhi(W_lo, m) + 2^(ls-1) (no carry) */
    mov     r4, r8
    ldr     r7, [sp, #L_M]
    uxth    r2, r4
    lsrs    r3, r4, #16
    uxth    r6, r7
    lsrs    r1, r7, #16
    movs    r0, r2
    muls    r0, r6
    muls    r2, r1
    muls    r6, r3
    muls    r1, r3
    adds    r2, r2, r6
    movs    r6, #0
    adcs    r6, r6, r6
    lsls    r6, r6, #16
    lsls    r3, r2, #16
    lsrs    r2, r2, #16
    adds    r2, r2, r6
    adds    r0, r0, r3
    adcs    r1, r1, r2
    ldr     r0, [sp, #L_LEAK_HALF]
    adds    r1, r1, r0
    /* leak = (low + W_hi m) >> ls */
    uxth    r3, r5
    asrs    r4, r5, #16
    uxth    r6, r7
    asrs    r2, r7, #16
    movs    r0, r3
    muls    r0, r6
    muls    r3, r2
    muls    r6, r4
    muls    r2, r4
    lsls    r4, r3, #16
    asrs    r3, r3, #16
    adds    r0, r0, r4
    adcs    r2, r2, r3
    lsls    r4, r6, #16
    asrs    r6, r6, #16
    adds    r0, r0, r4
    adcs    r2, r2, r6
    movs    r3, #0
    adds    r0, r0, r1
    adcs    r2, r2, r3
    ldr     r3, [sp, #L_LS]
    lsrs    r0, r0, r3
    ldr     r4, [sp, #L_NLS]
    movs    r6, r2
    lsls    r6, r6, r4
    orrs    r0, r0, r6
    asrs    r2, r2, r3
    /* W^ - leak */
    mov     r4, r8
    subs    r4, r4, r0
    sbcs    r5, r5, r2
    mov     r8, r4
    mov     r9, r5
    /* increment = (q gv_j + inc_half) >> s, < 2^61 */
    ldr     r4, [sp, #L_Q]
    mov     r7, r10
    uxth    r2, r4
    lsrs    r3, r4, #16
    uxth    r6, r7
    lsrs    r1, r7, #16
    movs    r0, r2
    muls    r0, r6
    muls    r2, r1
    muls    r6, r3
    muls    r1, r3
    adds    r2, r2, r6
    movs    r6, #0
    adcs    r6, r6, r6
    lsls    r6, r6, #16
    lsls    r3, r2, #16
    lsrs    r2, r2, #16
    adds    r2, r2, r6
    adds    r0, r0, r3
    adcs    r1, r1, r2
    ldr     r2, [sp, #L_INC_HALF]
    movs    r3, #0
    adds    r0, r0, r2
    adcs    r1, r1, r3
    ldr     r2, [sp, #L_S]
    lsrs    r0, r0, r2
    ldr     r3, [sp, #L_NS]
    movs    r4, r1
    lsls    r4, r4, r3
    orrs    r0, r0, r4
    lsrs    r1, r1, r2
    /* W^ + increment, INT64_MAX on overflow */
    mov     r2, r8
    mov     r3, r9
    adds    r2, r2, r0
    adcs    r3, r3, r1
    bvc     3f
    movs    r2, #0
    mvns    r2, r2
    lsrs    r3, r2, #1
3:  mov     r0, r11
    stm     r0!, {r2, r3}
    mov     r11, r0
    ldr     r1, [sp, #L_GV_END]
    cmp     r1, r12
    beq     4f
    b       .Lnode
4:  /* outer += (gx_i >> 1) int32((inner + 2^31) >> 32); next row */
    ldr     r0, [sp, #L_INNER]
    ldr     r1, [sp, #L_INNER + 4]
    movs    r2, #1
    lsls    r2, r2, #31
    movs    r3, #0
    adds    r0, r0, r2
    adcs    r1, r1, r3
    ldr     r7, [sp, #L_GXI]
    asrs    r7, r7, #1
    uxth    r3, r7
    asrs    r4, r7, #16
    uxth    r5, r1
    asrs    r2, r1, #16
    movs    r0, r3
    muls    r0, r5
    muls    r3, r2
    muls    r5, r4
    muls    r2, r4
    lsls    r4, r3, #16
    asrs    r3, r3, #16
    adds    r0, r0, r4
    adcs    r2, r2, r3
    lsls    r4, r5, #16
    asrs    r5, r5, #16
    adds    r0, r0, r4
    adcs    r2, r2, r5
    ldr     r3, [sp, #L_OUTER]
    ldr     r4, [sp, #L_OUTER + 4]
    adds    r3, r3, r0
    adcs    r4, r4, r2
    str     r3, [sp, #L_OUTER]
    str     r4, [sp, #L_OUTER + 4]
    ldr     r0, [sp, #L_ROWS]
    subs    r0, r0, #1
    str     r0, [sp, #L_ROWS]
    beq     .Ldone
    b       .Lrow
.Ldone:
    ldr     r0, [sp, #L_OUTER]
    ldr     r1, [sp, #L_OUTER + 4]
    add     sp, sp, #80
    pop     {r4-r7}
    mov     r8, r4
    mov     r9, r5
    mov     r10, r6
    mov     r11, r7
    pop     {r4-r7, pc}
    .size hddservo_nn_weights, . - hddservo_nn_weights
#endif
    .section .note.GNU-stack,"",%progbits
