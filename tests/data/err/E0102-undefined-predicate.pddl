(define (domain lights)
  (:requirements :typing :probabilistic-effects)
  (:types light)
  (:predicates (on ?l - light))
  (:action switch
    :parameters (?l - light)
    :precondition (not (onn ?l))
    :effect (on ?l)))
