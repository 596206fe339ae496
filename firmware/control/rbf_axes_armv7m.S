/* hddservo_rbf_axes for ARMv7-M (Cortex-M4): the per-axis Gaussians of the RBF grid, bit for bit
 * the C++ reference evaluate_rbf_axes_reference() (control/rbf_network.hpp has the arithmetic):
 * per axis p = value m (SMULL), and per centre
 *   t = p + K_i;  d' = floor(t / 2^s)              (s >= 32: t_hi >> (s - 32); s < 32: two words,
 *                                                   flushed if d' does not fit 32 bits)
 *   (hi:lo) = d'^2 + 2^23 (SMULL, 64 bits)        y = round(d'^2 / 2^24) = (hi:lo) >> 24
 *   hi >= 31 * 2^16  <=>  y >= 31 in Q24          -> 0 (exactly kFlushQ24 <= |d'|, and |d'| >= 8)
 *   exp2_neg_q24_below31(y), read off the two words: index = hi[15:8], w_h = hi[7:0],
 *   w_l = lo[31:24], n = hi >> 16.
 * 26 instructions per Gaussian for s >= 32, 32 for s < 32 (a flushed one 14..19).
 * void hddservo_rbf_axes(const RbfConfig* c (r0), int32 x (r1), int32 v (r2), Unit* gx (r3),
 *                        Unit* gv ([sp]), const int32* exp2_table ([sp + 4]))
 * Registers in the loops: r0 &K_i, r1 output, r2 end of the outputs, r3:r4 p, r5 s - 32 (s), r6
 * 32 - s (s < 32), r7 the table, r8 2^15, r9 1 (s >= 32); r10-r12, lr (and r6 / r9) temporaries. */
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_7M__)
    .syntax unified
    .thumb
    .section .text.hddservo_rbf_axes,"ax",%progbits
    .global hddservo_rbf_axes
    .type hddservo_rbf_axes, %function
    .thumb_func

    .equ C_NX, 0
    .equ C_NV, 4
    .equ C_AXIS_X, 64
    .equ C_AXIS_V, 128
    .equ L_C, 0             /* locals: the config, v */
    .equ L_V, 4
    .equ L_SIZE, 8
    .equ A_GV, L_SIZE + 36  /* stack arguments, above the locals and the 9 saved registers */
    .equ A_TABLE, L_SIZE + 40

/* From lo = r11 (low word of d'^2 + 2^23), hi = lr: the Gaussian in r12. \tw a temporary,
 * \one a register holding 1 (or none: then \tw is set to 1 first). */
    .macro EXP2 tw, one
    ubfx    r12, lr, #8, #8         /* table index */
    add     r12, r7, r12, lsl #2
    ldrd    r12, r10, [r12]         /* T[i], T[i+1] */
    sub     r10, r10, r12           /* dt = T[i+1] - T[i], (-2^22, 0] */
    lsr     r11, r11, #24           /* w_l */
    mla     r11, r10, r11, r8       /* b = dt w_l + 2^15 */
    uxtb    \tw, lr                 /* w_h */
    mul     \tw, r10, \tw           /* a = dt w_h */
    add     \tw, \tw, r11, asr #8
    add     r12, r12, \tw, asr #8   /* interpolated, (0, 2^30] */
    lsr     lr, lr, #16             /* n <= 30 */
    .ifb \one
    mov     \tw, #1
    lsl     \tw, \tw, lr
    .else
    lsl     \tw, \one, lr
    .endif
    add     r12, r12, \tw, lsr #1
    asr     r12, r12, lr            /* round(interpolated / 2^n) */
    .endm

/* One axis: r0 = &axis, r1 = the outputs, r2 = n, \value = the coordinate (not r0-r6). */
    .macro AXIS value
    cmp     r2, #0
    ble     .Ldone\@
    add     r2, r1, r2, lsl #2      /* end of the outputs */
    ldrd    r6, r5, [r0], #8        /* mantissa, shift; r0 = &offset[0] */
    smull   r3, r4, \value, r6      /* p */
    subs    r5, r5, #32
    blt     .Llow\@
.Lhigh\@:                           /* s >= 32: d' = t_hi >> (s - 32) */
    ldrd    r11, r12, [r0], #8      /* K_i */
    adds    r11, r3, r11
    adc     r12, r4, r12
    asr     r12, r12, r5            /* d' */
    smull   r11, lr, r12, r12
    adds    r11, r11, #0x800000
    adc     lr, lr, #0              /* d'^2 + 2^23 */
    cmp     lr, #0x1F0000
    bhs     .Lhigh_flush\@          /* y >= 31 in Q24 */
    EXP2    r6, r9
.Lhigh_store\@:
    str     r12, [r1], #4
    cmp     r1, r2
    bne     .Lhigh\@
    b       .Ldone\@
.Lhigh_flush\@:
    mov     r12, #0
    b       .Lhigh_store\@
.Llow\@:                            /* s < 32: d' = (t_lo >> s) | (t_hi << (32 - s)), t_hi >> s */
    add     r5, r5, #32
    rsb     r6, r5, #32
.Llow_loop\@:
    ldrd    r11, r12, [r0], #8
    adds    r11, r3, r11
    adc     r12, r4, r12
    lsr     r11, r11, r5
    lsl     lr, r12, r6
    orr     r11, r11, lr            /* d' low word */
    asr     r12, r12, r5            /* d' high word */
    cmp     r12, r11, asr #31
    bne     .Llow_flush\@           /* |d'| >= 2^31 */
    smull   r11, lr, r11, r11
    adds    r11, r11, #0x800000
    adc     lr, lr, #0
    cmp     lr, #0x1F0000
    bhs     .Llow_flush\@
    EXP2    r9
.Llow_store\@:
    str     r12, [r1], #4
    cmp     r1, r2
    bne     .Llow_loop\@
    b       .Ldone\@
.Llow_flush\@:
    mov     r12, #0
    b       .Llow_store\@
.Ldone\@:
    .endm

hddservo_rbf_axes:
    push    {r4-r11, lr}
    sub     sp, sp, #L_SIZE
    str     r0, [sp, #L_C]
    str     r2, [sp, #L_V]
    ldr     r7, [sp, #A_TABLE]
    mov     r8, #0x8000
    ldr     r2, [r0, #C_NX]
    add     r0, r0, #C_AXIS_X
    mov     r10, r1                 /* x */
    mov     r1, r3                  /* gx */
    mov     r9, #1
    AXIS    r10
    ldr     r0, [sp, #L_C]
    ldr     r10, [sp, #L_V]
    ldr     r1, [sp, #A_GV]
    mov     r9, #1                  /* (the s < 32 loop uses r9) */
    ldr     r2, [r0, #C_NV]
    add     r0, r0, #C_AXIS_V
    AXIS    r10
    add     sp, sp, #L_SIZE
    pop     {r4-r11, pc}
    .size hddservo_rbf_axes, . - hddservo_rbf_axes
#endif
