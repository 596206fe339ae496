/* hddservo_nn_weights for ARMv6-M (Cortex-M0+): the weight pass of the adaptive NN law on the
 * scaled 32-bit weights, bit for bit nn_weights_reference() (control/nn_weights.hpp has the
 * arithmetic and the bounds). ARMv6-M has MULS only (32 x 32 -> low 32 bits); every product here
 * fits 32 bits: per node floor(V gv / 2^16) = (V >> 16) gv + ((V & 0xffff) gv >> 16) (|V >> 16|,
 * gv <= 2^14) and the increment q gv (q < 2^17), three MULS and 20 instructions (22 on a sample
 * with halvings, which has its own copy of the loop: n comes from the stack, no register is free).
 * r0 = v (int32, row-major), r1 = const NnWeightFrame*; returns sum_i gx_i inner_i in r0:r1.
 * Node loop: r0 V, r1 gv_j, r2 r3 products, r4 q_i, r5 s_i, r6 v, r7 gv pointer; r8 inner,
 * r9 2^(s_i - 1), r10 2^30 - 1, r11 gv end; the rest on the stack. */
#if defined(__ARM_ARCH_6M__)
    .syntax unified
    .thumb
/* The node loop, twice: without (halve 0) and with the halving by n (halve 1; a shift by a
 * register needs n from the stack: no low register is free). */
    .macro node_loop halve
1:  ldr     r0, [r6]                /* V */
    ldm     r7!, {r1}               /* gv_j, Q14 */
    asrs    r2, r0, #16
    muls    r2, r1                  /* (V >> 16) gv */
    uxth    r3, r0
    muls    r3, r1                  /* (V & 0xffff) gv < 2^30 */
    lsrs    r3, r3, #16
    add     r8, r2
    add     r8, r3                  /* inner += floor(V gv / 2^16) */
    movs    r2, r4
    muls    r2, r1                  /* q gv */
    add     r2, r9
    lsrs    r2, r5                  /* the increment */
    adds    r0, r0, r2
    cmp     r0, r10
    ble     2f
    mov     r0, r10                 /* min(., 2^30 - 1) */
2:
    .if \halve
    ldr     r2, [sp, #L_HALVE]
    asrs    r0, r2                  /* halved n times: the scale was doubled n times */
    .endif
    stm     r6!, {r0}
    cmp     r7, r11
    bne     1b
    .endm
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
    .equ L_ROWP, 8
    .equ L_GX, 12
    .equ L_GV, 16
    .equ L_HALVE, 20
    .equ L_ROWS, 24
hddservo_nn_weights:
    push    {r4-r7, lr}
    mov     r4, r8
    mov     r5, r9
    mov     r6, r10
    mov     r7, r11
    push    {r4-r7}
    sub     sp, sp, #32
    mov     r6, r0
    movs    r0, #0
    str     r0, [sp, #L_OUTER]
    str     r0, [sp, #L_OUTER + 4]
    ldr     r2, [r1, #F_NX]
    cmp     r2, #0
    ble     .Ldone
    str     r2, [sp, #L_ROWS]
    ldr     r3, [r1, #F_NV]
    cmp     r3, #0
    ble     .Ldone
    ldr     r2, [r1, #F_GV]
    str     r2, [sp, #L_GV]
    lsls    r3, r3, #2
    adds    r3, r2, r3
    mov     r11, r3                 /* gv + nv */
    ldr     r2, [r1, #F_HALVE]
    str     r2, [sp, #L_HALVE]
    ldr     r2, [r1, #F_ROWS]
    str     r2, [sp, #L_ROWP]
    movs    r2, #1
    lsls    r2, r2, #30
    subs    r2, r2, #1
    mov     r10, r2                 /* 2^30 - 1 */
.Lrow:
    ldr     r1, [sp, #L_ROWP]
    ldm     r1!, {r2, r3, r4, r5}   /* gx, q, half, s */
    str     r1, [sp, #L_ROWP]
    str     r2, [sp, #L_GX]
    mov     r9, r4
    mov     r4, r3
    movs    r2, #0
    mov     r8, r2                  /* inner = 0 */
    ldr     r7, [sp, #L_GV]
    ldr     r2, [sp, #L_HALVE]
    cmp     r2, #0
    bne     .Lnode1
.Lnode0:
    node_loop 0
    b       .Lrow_end
.Lnode1:
    node_loop 1
.Lrow_end:
    /* outer += gx_i inner_i: gx <= 2^14, inner = IH 2^16 + IL, both partial products fit 32 bits */
    mov     r0, r8
    ldr     r1, [sp, #L_GX]
    asrs    r2, r0, #16
    muls    r2, r1                  /* gx IH */
    uxth    r3, r0
    muls    r3, r1                  /* gx IL < 2^30 */
    lsls    r0, r2, #16
    asrs    r1, r2, #16             /* r1:r0 = gx IH 2^16 */
    movs    r2, #0
    adds    r0, r0, r3
    adcs    r1, r1, r2
    ldr     r2, [sp, #L_OUTER]
    ldr     r3, [sp, #L_OUTER + 4]
    adds    r2, r2, r0
    adcs    r3, r3, r1
    str     r2, [sp, #L_OUTER]
    str     r3, [sp, #L_OUTER + 4]
    ldr     r0, [sp, #L_ROWS]
    subs    r0, r0, #1
    str     r0, [sp, #L_ROWS]
    bne     .Lrow
.Ldone:
    ldr     r0, [sp, #L_OUTER]
    ldr     r1, [sp, #L_OUTER + 4]
    add     sp, sp, #32
    pop     {r4-r7}
    mov     r8, r4
    mov     r9, r5
    mov     r10, r6
    mov     r11, r7
    pop     {r4-r7, pc}
    .size hddservo_nn_weights, . - hddservo_nn_weights
#endif
    .section .note.GNU-stack,"",%progbits
