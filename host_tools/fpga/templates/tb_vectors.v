// tb_vectors.v: a self-checking testbench that needs nothing but a Verilog simulator.
// It reads the stimulus (stimulus.txt: "tick rst wr code", one event a line, ticks
// rising) and drives it into gpc_pwm; it compares every change of the gate drives and of
// the loaded compare value, with its tick, against expected_gates.txt and
// expected_loads.txt ("tick value"), written by gpcemu's emulator for the same stimulus.
// One tick is 10 ns: the rising edge that starts tick k is at 10 k + 5 ns, inputs change
// at 10 k ns, outputs are sampled at 10 k + 9 ns. It knows how much evidence it must see
// (tb_vectors_expect.vh, written with the vectors): the ticks, and every stimulus, gate
// and compare event, no fewer and no more. Prints "PASS: N events" and finishes, or names
// the first mismatch or shortfall and stops with $fatal (a non-zero exit).
`timescale 1ns / 1ps
`default_nettype none
`include "gpc_pwm_params.vh"
`include "tb_vectors_expect.vh"

module tb_vectors;
    reg clk = 1'b0;
    reg rst = 1'b1;
    reg wr = 1'b0;
    reg signed [15:0] code = 16'sd0;
    wire [`GPC_PWM_CW-1:0] ctr, cmp_active, cmp_shadow;
    wire a_hi, a_lo, b_hi, b_lo;
    wire [3:0] gates = {a_hi, a_lo, b_hi, b_lo};

    always #5 clk = ~clk;

    gpc_pwm dut (.clk(clk), .rst(rst), .wr(wr), .code(code), .ctr(ctr),
                 .cmp_active(cmp_active), .cmp_shadow(cmp_shadow),
                 .a_hi(a_hi), .a_lo(a_lo), .b_hi(b_hi), .b_lo(b_lo));

    integer f_stim, f_gates, f_loads, n_ticks, r;
    integer tick;                   // the tick whose edge comes next
    integer s_tick, s_rst, s_wr, s_code;
    integer g_tick, g_val, l_tick, l_val;
    integer n_gates, n_loads, n_stim;
    reg [3:0] last_gates;
    reg [`GPC_PWM_CW-1:0] last_loads;
    reg seen_gates, seen_loads;     // a first value recorded
    reg have_stim, have_gate, have_load;

    // a bit that is 0 or 1 (not x or z before the first reset edge); true in a two-state
    // simulator such as Verilator
    function known(input b);
        known = (b === 1'b0) || (b === 1'b1);
    endfunction

    task next_stim;
        begin
            r = $fscanf(f_stim, "%d %d %d %d\n", s_tick, s_rst, s_wr, s_code);
            have_stim = (r == 4);
        end
    endtask

    task next_gate;
        begin
            r = $fscanf(f_gates, "%d %d\n", g_tick, g_val);
            have_gate = (r == 2);
        end
    endtask

    task next_load;
        begin
            r = $fscanf(f_loads, "%d %d\n", l_tick, l_val);
            have_load = (r == 2);
        end
    endtask

    initial begin
        f_stim = $fopen("stimulus.txt", "r");
        f_gates = $fopen("expected_gates.txt", "r");
        f_loads = $fopen("expected_loads.txt", "r");
        if (f_stim == 0 || f_gates == 0 || f_loads == 0)
            $fatal(1, "FAIL: stimulus.txt or an expected_*.txt is missing");
        r = $fscanf(f_stim, "%d\n", n_ticks);  // the first line: the ticks to run
        if (r != 1 || n_ticks != `TB_TICKS || n_ticks <= 0)
            $fatal(1, "FAIL: stimulus.txt says %0d ticks (read %0d values), this bundle's is %0d",
                   n_ticks, r, `TB_TICKS);
        n_stim = 0;
        n_gates = 0;
        n_loads = 0;
        seen_gates = 1'b0;
        seen_loads = 1'b0;
        last_gates = 4'd0;
        last_loads = 0;
        next_stim;
        next_gate;
        next_load;
        for (tick = 0; tick < n_ticks; tick = tick + 1) begin
            // inputs for this tick, 5 ns before its edge; between events rst and wr are
            // low and the code holds
            if (have_stim && s_tick == tick) begin
                rst = s_rst[0];
                wr = s_wr[0];
                code = s_code[15:0];
                n_stim = n_stim + 1;
                next_stim;
            end else begin
                rst = 1'b0;
                wr = 1'b0;
            end
            #9;  // the edge at 10 tick + 5, the outputs settled by 10 tick + 9
            if (known(^gates) && (!seen_gates || gates != last_gates)) begin
                if (!have_gate || g_tick != tick || g_val != gates) begin
                    $display("FAIL: gates %b at tick %0d, expected %0d at tick %0d (%0d matched)",
                             gates, tick, g_val, g_tick, n_gates);
                    $fatal(1);
                end else begin
                    n_gates = n_gates + 1;
                    last_gates = gates;
                    seen_gates = 1'b1;
                    next_gate;
                end
            end
            if (known(^cmp_active) && (!seen_loads || cmp_active != last_loads)) begin
                if (!have_load || l_tick != tick || l_val != cmp_active) begin
                    $display("FAIL: compare %0d at tick %0d, expected %0d at tick %0d (%0d matched)",
                             cmp_active, tick, l_val, l_tick, n_loads);
                    $fatal(1);
                end else begin
                    n_loads = n_loads + 1;
                    last_loads = cmp_active;
                    seen_loads = 1'b1;
                    next_load;
                end
            end
            if (tick == n_ticks - 1) begin
                // the verdict inside the loop: Verilator 5.006 (--timing) loses the
                // loop's updates to these variables after a loop that waits
                if (have_gate || have_load) begin
                    $display("FAIL: the run ended before tick %0d of the expected events",
                             have_gate ? g_tick : l_tick);
                    $fatal(1);
                end
                if (n_gates != `TB_GATE_EVENTS || n_loads != `TB_LOAD_EVENTS
                        || n_stim != `TB_STIM_EVENTS || have_stim) begin
                    $display("FAIL: saw %0d gate edges, %0d compare loads, %0d stimulus events; %0d, %0d, %0d expected (tb_vectors_expect.vh)",
                             n_gates, n_loads, n_stim, `TB_GATE_EVENTS, `TB_LOAD_EVENTS,
                             `TB_STIM_EVENTS);
                    $fatal(1);
                end
                $display("PASS: %0d events (%0d gate edges, %0d compare loads) over %0d ticks",
                         n_gates + n_loads, n_gates, n_loads, n_ticks);
            end
            #1;
        end
        $finish;
    end
endmodule

`default_nettype wire
