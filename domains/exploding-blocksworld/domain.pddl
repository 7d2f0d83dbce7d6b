;; Exploding Blocksworld in PPDDL, written for relplan: the same dynamics as
;; domain.rddl. A block may detonate the first time it is put down (0.4 on
;; the table, 0.1 on a block), destroying what is beneath it. Every action
;; costs 1; reaching the goal pays the problem's goal reward once.
(define (domain exploding-blocksworld)
  (:requirements :typing :negative-preconditions :equality
                 :conditional-effects :probabilistic-effects :rewards)
  (:types block)
  (:predicates (on ?a ?b - block) (on-table ?b - block) (clear ?b - block)
               (holding ?b - block) (hand-empty) (detonated ?b - block)
               (destroyed ?b - block) (table-destroyed))
  (:action pick-up
    :parameters (?a ?b - block)
    :precondition (and (hand-empty) (clear ?a) (on ?a ?b) (not (destroyed ?a)))
    :effect (and (holding ?a) (clear ?b) (not (hand-empty)) (not (on ?a ?b))
                 (decrease (reward) 1)))
  (:action pick-up-from-table
    :parameters (?b - block)
    :precondition (and (hand-empty) (clear ?b) (on-table ?b) (not (destroyed ?b)))
    :effect (and (holding ?b) (not (hand-empty)) (not (on-table ?b))
                 (decrease (reward) 1)))
  (:action put-down
    :parameters (?b - block)
    :precondition (and (holding ?b) (not (table-destroyed)))
    :effect (and (hand-empty) (on-table ?b) (not (holding ?b))
                 (when (not (detonated ?b))
                   (probabilistic 0.4 (and (detonated ?b) (table-destroyed))))
                 (decrease (reward) 1)))
  (:action put-on-block
    :parameters (?a ?b - block)
    :precondition (and (holding ?a) (clear ?b) (not (destroyed ?b)) (not (= ?a ?b)))
    :effect (and (hand-empty) (on ?a ?b) (not (holding ?a)) (not (clear ?b))
                 (when (not (detonated ?a))
                   (probabilistic 0.1 (and (detonated ?a) (destroyed ?b))))
                 (decrease (reward) 1))))
