"""SegmentLogger on a bare context: what it logs, and when."""

import copy
import dataclasses

import pytest
from pydrake.common.value import AbstractValue

from srnn_drake.core.timing import SegmentClock
from srnn_drake.systems.segment_logger import SegmentLogger
from srnn_drake.core.experience import Experience

CLOCK = SegmentClock(step_duration=0.05, steps=4)  # segments of 0.2 s


def at(logger, context, time, *, planning=None, task=None, experience=None):
    """Set the inputs that change, move to ``time`` and run the step update."""
    if planning is not None:
        logger.GetInputPort("planning_time").FixValue(context, planning)
    if task is not None:
        logger.GetInputPort("task").FixValue(context, task)
    if experience is not None:
        logger.GetInputPort("experience").FixValue(
            context, AbstractValue.Make(Experience(segment=experience)))
    context.SetTime(time)
    logger.ExecuteForcedEvents(context)


@pytest.fixture
def logger_and_context():
    logger = SegmentLogger(CLOCK)
    context = logger.CreateDefaultContext()
    logger.GetInputPort("lead").FixValue(context, [1.0, 0.04, 0.003])
    at(logger, context, 0.0, planning=[1.0, 0.002, 0.0], task=[0.0, 0.0, 0.0, 0.0],
       experience=-1)
    return logger, context


def test_a_segment_is_logged_with_its_plan_and_the_live_task_switches(logger_and_context):
    logger, context = logger_and_context
    at(logger, context, 0.10, task=[1.0, 1.0, 0.05, 0.0])  # reached at row 1
    at(logger, context, 0.15)
    at(logger, context, 0.20, planning=[2.0, 0.003, 1.0])  # segment 0 ends
    assert logger.Segments(context) == []  # its experience is not there yet
    at(logger, context, 0.25, experience=0)
    (logged,) = logger.GetOutputPort("log").Eval(context).segments
    assert logged.experience.segment == 0
    assert (logged.active_via, logged.plan_seconds) == (0, 0.002)
    assert (logged.reached_rows, logged.skipped_rows, logged.lead) == ((1,), (), 0.003)
    assert logger.Segments(context) == [logged]


def test_the_last_segment_and_a_switch_at_its_final_sample(logger_and_context):
    logger, context = logger_and_context
    at(logger, context, 0.20, planning=[2.0, 0.003, 1.0])
    at(logger, context, 0.25, experience=0)
    at(logger, context, 0.40, planning=[3.0, 0.004, 1.0])  # segment 1 ends the run
    # The task's sample at 0.40 (after the logger's update) skips the via point,
    # and the learner has closed segment 1 at the same instant.
    logger.GetInputPort("task").FixValue(context, [1.0, 0.0, 0.40, 1.0])
    logger.GetInputPort("experience").FixValue(context, AbstractValue.Make(Experience(segment=1)))
    segments = logger.Segments(context)
    assert [s.experience.segment for s in segments] == [0, 1]
    assert segments[1].skipped_rows == (4,) and segments[1].active_via == 1
    assert segments[1].plan_seconds == pytest.approx(0.003)
    assert len(logger.GetOutputPort("log").Eval(context).segments) == 1  # state untouched


def test_the_log_is_immutable_so_drake_state_copies_share_it(logger_and_context):
    logger, context = logger_and_context
    log = logger.GetOutputPort("log").Eval(context)
    assert copy.deepcopy(log) is log  # Drake clones abstract state by deepcopy
    with pytest.raises(dataclasses.FrozenInstanceError):
        log.segments = ()
