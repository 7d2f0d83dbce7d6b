(define (domain lights)
  (:requirements :typing :probabilistic-effects)
  (:types light)
  (:predicates (on ?l - light))
  (:action switch
    :parameters (?l - light)
    :precondition (not (on ?l))
    :effect (probabilistic -0.5 (on ?l))))
