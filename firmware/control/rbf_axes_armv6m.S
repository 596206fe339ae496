/* hddservo_rbf_axes for ARMv6-M (Cortex-M0+): the per-axis Gaussians of the RBF grid, bit for bit
 * the C++ reference evaluate_rbf_axes_reference() (control/rbf_network.hpp has the arithmetic):
 * per axis p = value m (one exact product from 16-bit halves), and per centre
 *   t = p + K_i;  d' = floor(t / 2^s)     (s >= 32: t_hi >> (s - 32); s < 32: two words, flushed
 *                                          if d' does not fit 32 bits)
 *   a = |d'|; a >= kFlushQ24 -> 0         (exactly where y >= 31 in Q24: exp2 gives 0)
 *   y = round(a^2 / 2^24) < 31 * 2^24 with 3 MULS, a = ah 2^16 + al (ah < 2^11):
 *       y = (ah^2 << 8) + ((ah al + (al^2 >> 17) + 64) >> 7)     (exact: tests/unit/test_rbf_axes.cpp)
 *   exp2_neg_q24_below31(y), with round(v / 2^n) = (((2 v) >> n) + 1) >> 1 for v in (0, 2^30].
 * 47 instructions per Gaussian for s >= 32, 54 for s < 32 (a flushed one 16..23).
 * void hddservo_rbf_axes(const RbfConfig* c (r0), int32 x (r1), int32 v (r2), Unit* gx (r3),
 *                        Unit* gv ([sp]), const int32* exp2_table ([sp + 4]))
 * Registers in the loops: r0 &K_i, r1 output, r2 s - 32 (s), r3-r7 temporaries, r8:r9 p,
 * r10 kFlushQ24, r11 the table, r12 2^15, lr end of the outputs; 32 - s (s < 32) on the stack. */
#if defined(__ARM_ARCH_6M__)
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
    .equ L_C, 0             /* locals: the config, v, 32 - s */
    .equ L_V, 4
    .equ L_NS, 8
    .equ L_SIZE, 16
    .equ A_GV, L_SIZE + 36  /* stack arguments, above the locals and the 9 saved registers */
    .equ A_TABLE, L_SIZE + 40

/* From a = |d'| in r5: the Gaussian in r4 (r3-r7 clobbered), or a branch to \flush. */
    .macro GAUSS flush
    cmp     r5, r10
    bhs     \flush                  /* a >= kFlushQ24 */
    uxth    r4, r5                  /* al */
    lsrs    r5, r5, #16             /* ah < 2^11 */
    movs    r6, r4
    muls    r6, r4                  /* al^2 < 2^32 */
    lsrs    r6, r6, #17
    muls    r4, r5                  /* ah al < 2^27 */
    adds    r4, r4, r6
    adds    r4, #64
    lsrs    r4, r4, #7
    muls    r5, r5, r5              /* ah^2 < 2^22 */
    lsls    r5, r5, #8
    adds    r5, r5, r4              /* y = round(a^2 / 2^24) */
    lsls    r4, r5, #8
    lsrs    r4, r4, #24             /* table index */
    lsls    r4, r4, #2
    add     r4, r11
    ldm     r4, {r4, r6}            /* T[i], T[i+1] */
    subs    r6, r6, r4              /* dt, (-2^22, 0] */
    uxtb    r7, r5                  /* w_l */
    muls    r7, r6
    add     r7, r12                 /* b = dt w_l + 2^15 */
    asrs    r7, r7, #8
    lsls    r3, r5, #16
    lsrs    r3, r3, #24             /* w_h */
    muls    r3, r6                  /* a = dt w_h */
    adds    r3, r3, r7
    asrs    r3, r3, #8
    adds    r4, r4, r3              /* interpolated, (0, 2^30] */
    lsrs    r5, r5, #24             /* n <= 30 */
    lsls    r4, r4, #1
    lsrs    r4, r5
    adds    r4, #1
    lsrs    r4, r4, #1              /* round(interpolated / 2^n) */
    .endm

/* t = p + K_i in r5:r4 (r0 advanced). */
    .macro OFFSET_SUM
    ldm     r0!, {r4, r5}
    mov     r3, r8
    adds    r4, r4, r3
    mov     r3, r9
    adcs    r5, r3
    .endm

/* One axis: r0 = &axis, r1 = the outputs, r2 = n, r3 = the coordinate. */
    .macro AXIS
    cmp     r2, #0
    bgt     .Lsome\@
    b       .Ldone\@               /* (out of a conditional branch's range) */
.Lsome\@:
    lsls    r2, r2, #2
    adds    r2, r2, r1
    mov     lr, r2                  /* end of the outputs */
    ldr     r4, [r0]                /* mantissa */
    uxth    r5, r3                  /* p = value m from 16-bit halves (fixed/mul.hpp smul_v6m) */
    asrs    r6, r3, #16
    uxth    r7, r4
    asrs    r4, r4, #16
    movs    r2, r5
    muls    r2, r7
    muls    r5, r4
    muls    r7, r6
    muls    r4, r6
    lsls    r6, r5, #16
    asrs    r5, r5, #16
    adds    r2, r2, r6
    adcs    r4, r5
    lsls    r6, r7, #16
    asrs    r7, r7, #16
    adds    r2, r2, r6
    adcs    r4, r7
    mov     r8, r2
    mov     r9, r4
    ldr     r2, [r0, #4]            /* shift */
    adds    r0, #8                  /* &offset[0] */
    subs    r2, #32
    blt     .Llow\@
.Lhigh\@:                           /* s >= 32: d' = t_hi >> (s - 32) */
    OFFSET_SUM
    asrs    r5, r2                  /* d' */
    asrs    r3, r5, #31
    adds    r5, r5, r3
    eors    r5, r3                  /* a = |d'| */
    GAUSS   .Lhigh_flush\@
.Lhigh_store\@:
    stm     r1!, {r4}
    cmp     r1, lr
    bne     .Lhigh\@
    b       .Ldone\@
.Lhigh_flush\@:
    movs    r4, #0
    b       .Lhigh_store\@
.Llow\@:                            /* s < 32: d' = (t_lo >> s) | (t_hi << (32 - s)), t_hi >> s */
    adds    r2, #32
    movs    r3, #32
    subs    r3, r3, r2
    str     r3, [sp, #L_NS]
.Llow_loop\@:
    OFFSET_SUM
    lsrs    r4, r2
    ldr     r3, [sp, #L_NS]
    movs    r6, r5
    lsls    r6, r3
    orrs    r4, r6                  /* d' low word */
    asrs    r5, r2                  /* d' high word: must be its sign */
    asrs    r6, r4, #31
    cmp     r5, r6
    bne     .Llow_flush\@           /* |d'| >= 2^31 */
    adds    r4, r4, r5
    eors    r5, r4                  /* a = |d'| */
    GAUSS   .Llow_flush\@
.Llow_store\@:
    stm     r1!, {r4}
    cmp     r1, lr
    bne     .Llow_loop\@
    b       .Ldone\@
.Llow_flush\@:
    movs    r4, #0
    b       .Llow_store\@
.Ldone\@:
    .endm

hddservo_rbf_axes:
    push    {r4-r7, lr}
    mov     r4, r8
    mov     r5, r9
    mov     r6, r10
    mov     r7, r11
    push    {r4-r7}
    sub     sp, sp, #L_SIZE
    str     r0, [sp, #L_C]
    str     r2, [sp, #L_V]
    ldr     r4, [sp, #A_TABLE]
    mov     r11, r4
    ldr     r4, =93411586           /* kFlushQ24 */
    mov     r10, r4
    movs    r4, #128
    lsls    r4, r4, #8
    mov     r12, r4                 /* 2^15 */
    ldr     r2, [r0, #C_NX]
    adds    r0, #C_AXIS_X
    movs    r4, r1                  /* x */
    movs    r1, r3                  /* gx */
    movs    r3, r4
    AXIS
    ldr     r0, [sp, #L_C]
    ldr     r3, [sp, #L_V]
    ldr     r1, [sp, #A_GV]
    ldr     r2, [r0, #C_NV]
    adds    r0, #C_AXIS_V
    AXIS
    add     sp, sp, #L_SIZE
    pop     {r4-r7}
    mov     r8, r4
    mov     r9, r5
    mov     r10, r6
    mov     r11, r7
    pop     {r4-r7, pc}
    .ltorg
    .size hddservo_rbf_axes, . - hddservo_rbf_axes
#endif
