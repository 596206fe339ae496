/* hddservo_nn_weights for ARMv7-M (Cortex-M4): the weight pass of the adaptive NN law, bit for bit
 * the C++ reference AdaptiveNnController::update_weights<false> (see nn_weights.hpp for the
 * arithmetic). 33 instructions per node; r0 = w (int64 Q59, row-major), r1 = const NnWeightFrame*;
 * returns W^ . S (Q53) in r0:r1. */
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_7M__)
    .syntax unified
    .thumb
    .text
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
    .equ L_LEAK_HALF, 0
    .equ L_INC_HALF, 4
    .equ L_S, 8
    .equ L_NS, 12
    .equ L_Q, 16
    .equ L_FRAME, 20
    .equ L_GX, 24
    .equ L_ROWS, 28
    .equ L_OUTER, 32
    .equ L_P32, 40
    .equ L_QSHIFT, 44
    .equ L_GXI, 48
hddservo_nn_weights:
    push    {r4-r11, lr}
    sub     sp, sp, #60
    movs    r2, #0
    movs    r3, #0
    strd    r2, r3, [sp, #L_OUTER]
    ldr     r4, [r1, #F_NX]
    cmp     r4, #0
    ble     .Ldone
    str     r4, [sp, #L_ROWS]
    ldr     r4, [r1, #F_NV]
    cmp     r4, #0
    ble     .Ldone
    ldr     r4, [r1, #F_LEAK_HALF]
    str     r4, [sp, #L_LEAK_HALF]
    ldr     r4, [r1, #F_INC_HALF]
    str     r4, [sp, #L_INC_HALF]
    ldr     r4, [r1, #F_S]
    str     r4, [sp, #L_S]
    ldr     r4, [r1, #F_NS]
    str     r4, [sp, #L_NS]
    ldr     r4, [r1, #F_GX]
    str     r4, [sp, #L_GX]
    ldr     r4, [r1, #F_P32]
    str     r4, [sp, #L_P32]
    ldr     r4, [r1, #F_QSHIFT]
    str     r4, [sp, #L_QSHIFT]
    str     r1, [sp, #L_FRAME]
    ldr     r10, [r1, #F_LEAK_M]
    ldr     r12, [r1, #F_LEAK_S]
    ldr     lr, [r1, #F_LEAK_NS]
.Lrow:
    /* q_i = ((p32 gx_i + 2^29) >> 30) >> q_shift: p32, gx_i >= 0 and the sum < 2^61 */
    ldr     r1, [sp, #L_GX]
    ldr     r6, [r1], #4
    str     r1, [sp, #L_GX]
    str     r6, [sp, #L_GXI]
    ldr     r5, [sp, #L_P32]
    smull   r7, r8, r5, r6
    adds    r7, r7, #0x20000000
    adc     r8, r8, #0
    lsr     r7, r7, #30
    orr     r7, r7, r8, lsl #2
    ldr     r5, [sp, #L_QSHIFT]
    lsr     r7, r7, r5
    str     r7, [sp, #L_Q]
    /* r2 = gv + nv (end), r1 = -4 nv (index up to 0), inner = 0 (r3 lo, r11 hi) */
    ldr     r1, [sp, #L_FRAME]
    ldr     r4, [r1, #F_NV]
    ldr     r2, [r1, #F_GV]
    add     r2, r2, r4, lsl #2
    rsb     r1, r4, #0
    lsl     r1, r1, #2
    movs    r3, #0
    mov     r11, #0
.Lnode:
    ldrd    r4, r5, [r0]            /* W^: r4 lo, r5 hi */
    ldr     r6, [r2, r1]            /* gv_j */
    asr     r7, r6, #1
    smlal   r3, r11, r5, r7         /* inner += W_hi (gv_j >> 1) */
    umull   r7, r8, r4, r10         /* r8 = umulhi(W_lo, m) */
    ldr     r9, [sp, #L_LEAK_HALF]
    add     r8, r8, r9              /* + 2^(ls-1): no carry (< 2^31 + 2^30) */
    mov     r7, #0
    smlal   r8, r7, r5, r10         /* (r8, r7) = low + W_hi m */
    lsr     r8, r8, r12             /* >> ls */
    lsl     r9, r7, lr
    orr     r8, r8, r9
    asr     r7, r7, r12
    subs    r4, r4, r8              /* W^ - leak */
    sbc     r5, r5, r7
    ldr     r7, [sp, #L_INC_HALF]
    mov     r8, #0
    ldr     r9, [sp, #L_Q]
    umlal   r7, r8, r9, r6          /* (r7, r8) = inc_half + q gv_j, < 2^61 */
    ldr     r9, [sp, #L_S]
    lsr     r7, r7, r9              /* >> s */
    ldr     r6, [sp, #L_NS]
    lsl     r6, r8, r6
    orr     r7, r7, r6
    lsr     r8, r8, r9
    adds    r4, r4, r7              /* + increment, INT64_MAX on overflow */
    adcs    r5, r5, r8
    itt     vs
    movvs   r4, #-1
    mvnvs   r5, #0x80000000
    strd    r4, r5, [r0], #8
    adds    r1, r1, #4
    bne     .Lnode
    /* outer += (gx_i >> 1) int32((inner + 2^31) >> 32); next row */
    adds    r3, r3, #0x80000000
    adc     r11, r11, #0
    ldr     r6, [sp, #L_GXI]
    asr     r6, r6, #1
    ldrd    r3, r4, [sp, #L_OUTER]
    smlal   r3, r4, r6, r11
    strd    r3, r4, [sp, #L_OUTER]
    ldr     r4, [sp, #L_ROWS]
    subs    r4, r4, #1
    str     r4, [sp, #L_ROWS]
    bne     .Lrow
.Ldone:
    ldrd    r0, r1, [sp, #L_OUTER]
    add     sp, sp, #60
    pop     {r4-r11, pc}
    .size hddservo_nn_weights, . - hddservo_nn_weights
#endif
    .section .note.GNU-stack,"",%progbits
