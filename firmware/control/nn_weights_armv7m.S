/* hddservo_nn_weights for ARMv7E-M (Cortex-M4, DSP instructions): the weight pass of the adaptive
 * NN law on the scaled 32-bit weights, bit for bit nn_weights_reference() (control/nn_weights.hpp
 * has the arithmetic and the bounds). 11 instructions per node:
 *   SMLAWB  inner += floor(V gv / 2^16)          (32 x 16 -> top 32 bits of the 48-bit product)
 *   MLA     t = q gv + 2^(s-1);  LSR t >> s      (the increment, < 2^30)
 *   ADD, SSAT #31 (min(V + t, 2^30 - 1); V + t >= -2^30), ASR by n (the halvings, n in [0, 31])
 * r0 = v (int32, row-major), r1 = const NnWeightFrame*; returns sum_i gx_i inner_i in r0:r1.
 * Registers: r0 v, r1 rows, r2 gv end, r3 node index (-4 nv .. 0), r4 inner, r5 n, r6 gx_i,
 * r7 q_i, r8 2^(s_i - 1), lr s_i, r9 V, r10 gv_j, r11 t, r12 rows end; outer on the stack. */
#if defined(__ARM_ARCH_7EM__)
    .syntax unified
    .thumb
    .section .text.hddservo_nn_weights,"ax",%progbits
    .global hddservo_nn_weights
    .type hddservo_nn_weights, %function
    .thumb_func
/* NnWeightFrame */
    .equ F_ROWS, 0
    .equ F_GV, 4
    .equ F_NV, 8
    .equ F_NX, 12
    .equ F_HALVE, 16
/* locals */
    .equ L_OUTER, 0
    .equ L_NODE0, 8
hddservo_nn_weights:
    push    {r4-r11, lr}
    sub     sp, sp, #12
    movs    r4, #0
    str     r4, [sp, #L_OUTER]
    str     r4, [sp, #L_OUTER + 4]
    ldr     r3, [r1, #F_NV]
    ldr     r12, [r1, #F_NX]
    ldr     r2, [r1, #F_GV]
    ldr     r5, [r1, #F_HALVE]
    ldr     r1, [r1, #F_ROWS]
    cmp     r3, #0
    ble     .Ldone
    cmp     r12, #0
    ble     .Ldone
    add     r2, r2, r3, lsl #2      /* gv + nv */
    rsb     r3, r3, #0
    lsl     r3, r3, #2
    str     r3, [sp, #L_NODE0]      /* -4 nv */
    add     r12, r1, r12, lsl #4    /* rows + nx (16 bytes each) */
.Lrow:
    ldm     r1!, {r6, r7, r8, lr}   /* gx, q, half, s */
    movs    r4, #0
    ldr     r3, [sp, #L_NODE0]
.Lnode:
    ldr     r9, [r0]                /* V */
    ldr     r10, [r2, r3]           /* gv_j, Q14 */
    smlawb  r4, r9, r10, r4         /* inner += floor(V gv / 2^16) */
    mla     r11, r7, r10, r8        /* q gv + 2^(s-1), < 2^31 + 2^30 */
    lsr     r11, r11, lr            /* the increment */
    add     r9, r9, r11
    ssat    r9, #31, r9             /* min(., 2^30 - 1) */
    asr     r9, r9, r5              /* halved when the scale was doubled */
    str     r9, [r0], #4
    adds    r3, r3, #4
    bne     .Lnode
    ldrd    r9, r10, [sp, #L_OUTER]
    smlal   r9, r10, r6, r4         /* outer += gx_i inner_i */
    strd    r9, r10, [sp, #L_OUTER]
    cmp     r1, r12
    bne     .Lrow
.Ldone:
    ldrd    r0, r1, [sp, #L_OUTER]
    add     sp, sp, #12
    pop     {r4-r11, pc}
    .size hddservo_nn_weights, . - hddservo_nn_weights
#endif
    .section .note.GNU-stack,"",%progbits
