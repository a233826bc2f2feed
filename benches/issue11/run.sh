#!/usr/bin/env bash
# Issue 11 measurements: peak memory of long `vdbench run`s (VmHWM as
# /usr/bin/time -v reports "Maximum resident set size") and the cost of
