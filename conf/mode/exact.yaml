# @package _global_
# Exact mode in one knob: Fu et al.'s exact FQI over every (s, a) of a tabular MDP, the same
# config as algo=fqi trainer=exact (which still work). Choose the distribution with
# algo/weighting=onpolicy|replay|uniform|per|discor|discor_oracle.
defaults:
  - override /algo: fqi
  - override /trainer: exact
