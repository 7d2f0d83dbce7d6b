(define (domain lights)
  (:requirements :typing)
  (:types light)
  (:predicates (on ?l - light))
  (:action switch
    :parameters (?l - light)
    :precondition (not (on ?l))
    :effect (on ?l)))

(define (problem two)
  (:domain lights)
  (:objects l1 l2 - light)
  (:init (on l3))
  (:goal (and (on l1) (on l2))))
