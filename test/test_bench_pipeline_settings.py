"""benchmark pipeline: a DDS-recorder session is not run behind a real-time lockstep loop."""

from dlc_ros.bench import pipeline


def test_real_time_loop_skips_the_session_of_a_recorder_outside_its_class():
    S = pipeline.Settings
    assert pipeline._starves_recorder(S(loop_scheduling='fifo:50'))
    assert pipeline._starves_recorder(S(loop_scheduling='fifo:50', recorder_scheduling='batch'))
    assert not pipeline._starves_recorder(S())
    assert not pipeline._starves_recorder(S(loop_scheduling='batch'))
    assert not pipeline._starves_recorder(S(loop_scheduling='fifo:50',
                                            recorder_scheduling='fifo:40'))


def test_lockstep_figures_come_from_the_simulators_sim_time():
    # (wall s, sim time s) of the simulator's /diagnostics: 2.5 s of sim time in 1 s
    samples = [(10.0, 4.0), (10.5, 5.25), (11.0, 6.5)]
    assert pipeline._rtf(samples) == 2.5
    assert pipeline._rtf(samples[:1]) is None
    assert pipeline._time_span(samples) == (4.0, 6.5)
    assert pipeline._stamp_span([(0.0, 1.0), (0.1, 1.002)]) == (1.0, 1.002)
    assert not pipeline.Settings().probe_states  # no reader of every state by default
