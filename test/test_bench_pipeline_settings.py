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
